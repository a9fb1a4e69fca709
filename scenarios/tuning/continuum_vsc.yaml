# Paper 004's baseline on its own system, the three-module continuum robot: the VSC,
# tuned as hard as FBSA-VSC (continuum_fbsa_vsc.yaml: the same objective, seeds and
# shared bounds; docs/tuning.md, "Equal budgets").
#
# Paper 004 prints none of its gains (docs/controllers/vsc.md §7, interpretation A24).
name: continuum_vsc
scenario: ../continuum_vsc.yaml
description: VSC of paper 004 on the continuum robot (steps of every module's length and bending, noise load); the gains the paper leaves free.
parameters:
  # lambda of S = e_dot + lambda e, per joint: from 0.5 s to 25 ms as on the arm
  # (arm_vsc.yaml), the untuned 10 inside.
  controller.slope: {low: 2, high: 40}
  # phi of sat(S/phi): the untuned 0.2 within a factor of 10 down and 5 up, as on the arm.
  controller.boundary_layer: {low: 0.02, high: 1}
  # K1 sat(S/phi) in generalized force units: the untuned 5 within a factor of 10 either
  # way; 50 is half the peak actuator force of the untuned run (110 N).
  controller.K1: {low: 0.5, high: 50}
  # K2 S and K3 int S: the untuned 20 each within a factor of 20 down and 5 up; K3 = 0
  # (no integral action) is allowed, hence linear.
  controller.K2: {low: 1, high: 100}
  controller.K3: {low: 0, high: 100, log: false}
# The paper compares the overshoot of the three lengths s1-s3 (16 % against none); the
# IAE of every length and bending keeps a slow response from winning, the ISV bounds the
# gains. Weights: 1 % of overshoot counts as 0.001 (the untuned VSC's 16 % then weighs
# 0.016 beside s1's IAE of 0.013); the ISV, 6.5e4 mostly from holding against gravity and
# the springs, weighs 0.0065.
objective:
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
seeds: 2             # the noise load differs per seed
held_out_seeds: 4
sampler: tpe
batch: 8
