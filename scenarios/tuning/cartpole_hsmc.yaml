# Paper 001's model-based rival on the cart-pole: the HSMC with the true f and b, tuned
# with the same objective and seeds as the HFSMC (cartpole_hfsmc.yaml; docs/tuning.md,
# "Equal budgets").
name: cartpole_hsmc
scenario: ../cartpole_hsmc.yaml
description: Model-based hierarchical SMC on paper 001's regulation task; its top surface, gain, switching gain and layer.
parameters:
  # a1, k and eps: the same bounds as the HFSMC's (cartpole_hfsmc.yaml says why each).
  controller.a1: {low: -3, high: -0.3, log: false}
  controller.k: {low: 2, high: 50}
  controller.boundary_layer: {low: 0.01, high: 0.1}
  # eta of eta sat(S/eps), the model-based law's counterpart of the HFSMC's w_hat: the
  # untuned 0.5 within a factor of 10 either way (it must cover |a1 d1 + d2| near the origin).
  controller.switching_gain: {low: 0.05, high: 5}
objective:           # the same as cartpole_hfsmc.yaml's (it says why the weight)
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
