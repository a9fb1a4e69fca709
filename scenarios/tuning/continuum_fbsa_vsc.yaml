# Paper 004's proposal on its own continuum robot: FBSA-VSC, tuned with the same
# objective, seeds and shared bounds as its baseline continuum_vsc.yaml (docs/tuning.md,
# "Equal budgets").
#
# Paper 004 prints none of its gains (docs/controllers/vsc.md §7, interpretation A24).
name: continuum_fbsa_vsc
scenario: ../continuum_fbsa_vsc.yaml
description: FBSA-VSC of paper 004 on the continuum robot (steps of every module's length and bending, noise load); the gains the paper leaves free.
parameters:
  # lambda, phi and K1 as for the VSC (continuum_vsc.yaml says why each bound).
  controller.slope: {low: 2, high: 40}
  controller.boundary_layer: {low: 0.02, high: 1}
  controller.K1: {low: 0.5, high: 50}
  # k2 of the backstepping's second step: from 1 to 50 (a 20 ms time constant, 200
  # control periods), the untuned 10 inside.
  controller.k2: {low: 1, high: 50}
  # gamma of theta' = -gamma S zeta(S): the untuned 5 within a factor of 10 either way.
  controller.gamma: {low: 0.5, high: 50}
objective:           # the same as continuum_vsc.yaml's (it says why each weight)
  terms:
    - {metric: outputs.s1.iae, weight: 1}
    - {metric: outputs.s2.iae, weight: 1}
    - {metric: outputs.s3.iae, weight: 1}
    - {metric: outputs.theta1.iae, weight: 1}
    - {metric: outputs.theta2.iae, weight: 1}
    - {metric: outputs.theta3.iae, weight: 1}
    - {metric: outputs.s1.overshoot, weight: 0.001}
    - {metric: outputs.s2.overshoot, weight: 0.001}
    - {metric: outputs.s3.overshoot, weight: 0.001}
    - {metric: control.isv, weight: 1.0e-7}
  failed: 1.0e6
  aggregate: mean
seeds: 2
held_out_seeds: 4
sampler: tpe
batch: 8
