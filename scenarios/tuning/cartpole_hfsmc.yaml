# Paper 001's proposal on the cart-pole: the HFSMC, tuned with the same objective and
# seeds as the model-based HSMC (cartpole_hsmc.yaml; docs/tuning.md, "Equal budgets").
#
# Paper 001 prints its gains (docs/controllers/hierarchical_smc.md §11) but with the
# unstable sign of a1; tuning asks how much of the regulation is the printed gains'.
name: cartpole_hfsmc
scenario: ../cartpole_hfsmc.yaml
description: HFSMC of paper 001 regulating the cart-pole from 30 degrees; its top surface, gain, layer and gamma_w.
parameters:
  # a1 of S = a1 s1 + s2: negative is the stable sign (docs/models/cartpole.md §6); |a1|
  # from 0.3 to 3 around the printed 1.1. Negative, hence linear.
  controller.a1: {low: -3, high: -0.3, log: false}
  # k of k S: the printed 10 within a factor of 5 down and up.
  controller.k: {low: 2, high: 50}
  # eps of sat(S/eps): the printed 0.03 within a factor of 3 either way.
  controller.boundary_layer: {low: 0.01, high: 0.1}
  # gamma_w of the switching gain's learning law: the printed 0.2 within a factor of 10 either way.
  controller.learning_rates.w: {low: 0.02, high: 2}
# Paper 001 shows both states regulated to zero (Figs. 1-2); the IAE of the pole angle x1
# and of the cart x3 measures how fast, the ISV keeps the gains bounded. Weight: the
# untuned HFSMC's 90 N^2 s weighs 0.009 beside IAEs of 0.13 and 0.44.
objective:
  terms:
    - {metric: outputs.x1.iae, weight: 1}
    - {metric: outputs.x3.iae, weight: 1}
    - {metric: control.isv, weight: 1.0e-4}
  failed: 1.0e6
  aggregate: mean
seeds: 1             # deterministic: the disturbances are fixed functions of the state
held_out_seeds: 1
sampler: tpe
batch: 8
