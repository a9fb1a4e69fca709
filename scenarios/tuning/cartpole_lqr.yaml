# The LQR weights of the cart-pole baseline (scenarios/cartpole_lqr.yaml) on paper 001's regulation task
# (docs/tuning.md). The pole's and the cart's IAE are weighed equally; the control effort (ISV, N^2 s) enters
# at 1e-4, so that 1000 N^2 s of effort costs as much as 0.1 rad s of pole error.
name: cartpole_lqr
scenario: cartpole_lqr
description: >
  LQR weights Q (pole angle, cart position) and R of the cart-pole baseline, tuned for the
  pole's and the cart's IAE plus a small price on the control effort.
parameters:
  controller.Q[0]: {low: 1, high: 10000}      # pole-angle weight: four decades around the bundled 100
  controller.Q[2]: {low: 0.1, high: 1000}     # cart-position weight: four decades around the bundled 10
  controller.R: {low: 1.0e-4, high: 1}        # input weight: two decades either side of the bundled 0.01
objective:
  terms:
    - {metric: outputs.x1.iae, weight: 1}     # pole angle, rad s
    - {metric: outputs.x3.iae, weight: 1}     # cart position, m s
    - {metric: control.isv, weight: 1.0e-4}   # N^2 s
  failed: 1.0e6                               # a fallen pole: far above any run that holds it (IAE < 10)
  aggregate: mean
seeds: 1                                      # the scenario is deterministic: one seed is every seed
held_out_seeds: 1
sampler: tpe
batch: 8
