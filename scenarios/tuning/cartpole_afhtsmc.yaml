# Paper 000's proposal on the cart-pole: AFHTSMC, tuned with the same objective and seeds
# as its linear-surface comparison (cartpole_afhsmc.yaml; docs/tuning.md, "Equal budgets").
#
# Paper 000 prints only the surface slopes c_i and the learning laws' form; a1, k, k_s,
# eps and gamma_w are the reconstruction's choices (docs/controllers/hierarchical_smc.md
# §11, interpretation A8), and gamma_w alone decides the ordering at the bundled values
# (sweeps/paper000_gamma_w.yaml).
name: cartpole_afhtsmc
scenario: ../cartpole_afhtsmc.yaml
description: AFHTSMC of paper 000 on the cart-pole tracking task; the gains the paper leaves free.
parameters:
  # a1 of S = a1 s1 + s2: negative is the stable sign (docs/models/cartpole.md §6); |a1|
  # from 0.3 to 3 around paper 001's printed 1.1. Negative, hence linear.
  controller.a1: {low: -3, high: -0.3, log: false}
  # k of the top surface's k S: 10 diverges while f_hat is unlearned (A8), 12 keeps a
  # margin; 60 is three times the untuned 20.
  controller.k: {low: 12, high: 60}
  # eps of sat(S/eps): the untuned 0.03 within a factor of 3 either way.
  controller.boundary_layer: {low: 0.01, high: 0.1}
  # gamma_w, the learning rate of the switching gain w_hat: the range of the robustness
  # sweep of paper 000 (sweeps/paper000_gamma_w.yaml, 0.05 to 50).
  controller.learning_rates.w: {low: 0.05, high: 50}
  # k_s of the per-subsystem reaching term k_s sat(s_i/eps) (AFHTSMC only: AFHSMC has none,
  # A18): the untuned 5 within a factor of 10 down and 4 up.
  controller.reaching_gain: {low: 0.5, high: 20}
# The paper compares how fast the top surface settles and how well both references are
# tracked (Figs. 3-8); the IAE of the pole angle x1 and the cart x3 measures the tracking
# (a surface that settles late leaves a large IAE), the ISV keeps the gains bounded.
# Weight: the untuned ISV of 1.9e3 N^2 s weighs 0.19 beside IAEs of 1.4 and 2.3.
objective:
  terms:
    - {metric: outputs.x1.iae, weight: 1}
    - {metric: outputs.x3.iae, weight: 1}
    - {metric: control.isv, weight: 1.0e-4}
  failed: 1.0e6
  aggregate: mean
seeds: 1             # deterministic: the disturbances are fixed functions of the state and time
held_out_seeds: 1
sampler: tpe
batch: 8
