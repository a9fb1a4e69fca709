# Paper 000's comparison on the cart-pole: AFHSMC (linear surfaces), tuned as hard as the
# AFHTSMC (cartpole_afhtsmc.yaml: the same objective, seeds and shared bounds;
# docs/tuning.md, "Equal budgets").
name: cartpole_afhsmc
scenario: ../cartpole_afhsmc.yaml
description: AFHSMC of paper 000 on the cart-pole tracking task; the gains the paper leaves free.
parameters:
  # a1, k, eps and gamma_w: the same bounds as the AFHTSMC's (cartpole_afhtsmc.yaml says
  # why each). AFHSMC has no per-subsystem reaching term (A18), so no k_s.
  controller.a1: {low: -3, high: -0.3, log: false}
  controller.k: {low: 12, high: 60}
  controller.boundary_layer: {low: 0.01, high: 0.1}
  controller.learning_rates.w: {low: 0.05, high: 50}
objective:           # the same as cartpole_afhtsmc.yaml's (it says why the weight)
  terms:
    - {metric: outputs.x1.iae, weight: 1}
    - {metric: outputs.x3.iae, weight: 1}
    - {metric: control.isv, weight: 1.0e-4}
  failed: 1.0e6
  aggregate: mean
seeds: 1
held_out_seeds: 1
sampler: tpe
batch: 8
