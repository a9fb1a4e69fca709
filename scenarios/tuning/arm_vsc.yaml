# The gains of paper 004's classical VSC on the two-link arm (scenarios/arm_vsc.yaml; the law:
# docs/controllers/vsc.md §3, Q = D_hat (q_ddot_d - lambda e_dot) + h_hat - K1 sat(S/phi) - K2 S - K3 int S),
# tuned for the step to [pi/4, pi/4] under the scenario's band-limited noise load (docs/tuning.md).
name: arm_vsc
scenario: arm_vsc
description: >
  Surface slope, boundary layer and the three switching gains of the classical VSC on the
  two-link arm, tuned for the IAE of both joints plus a price on the torque (ISV), over
  four noise seeds.
parameters:
  controller.slope: {low: 1, high: 100}           # lambda [1/s]: time constants of the surface from 1 s to 10 ms
                                                  # (the bundled 10; faster than 100 the 1 kHz control loop
                                                  # samples the surface's dynamics too coarsely)
  controller.boundary_layer: {low: 0.01, high: 2} # phi [rad/s]: from a near-discontinuous switch to a layer
                                                  # ten times the bundled 0.2
  controller.K1: {low: 0.1, high: 300}            # switching gain [N m]: up to ten times the bundled 30
  controller.K2: {low: 0.1, high: 300}            # proportional gain on S [N m s/rad]: around the bundled 20
  controller.K3: {low: 0.1, high: 300}            # integral gain on S [N m/rad]: around the bundled 35, whose
                                                  # wind-up gives the paper's overshoot
objective:
  terms:
    - {metric: outputs.x1.iae, weight: 1}         # joint 1, rad s
    - {metric: outputs.x2.iae, weight: 1}         # joint 2, rad s
    - {metric: control.isv, weight: 1.0e-5}       # N^2 m^2 s: the bundled gains spend ~1.1e4 of it on a step,
                                                  # which this weight prices at ~0.1, a fifth of their IAEs
  failed: 1.0e6                                   # a run that diverges: far above any that ends ok
  aggregate: mean
seeds: 4                                          # four draws of the noise load
held_out_seeds: 4
sampler: tpe
batch: 8
