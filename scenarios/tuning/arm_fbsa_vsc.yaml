# Paper 004's proposal on the two-link arm: FBSA-VSC, tuned with the same objective,
# seeds and shared bounds as its baseline arm_vsc.yaml (docs/tuning.md, "Equal budgets").
#
# Paper 004 prints none of its gains (docs/controllers/vsc.md §5, interpretation A24).
name: arm_fbsa_vsc
scenario: ../arm_fbsa_vsc.yaml
description: FBSA-VSC of paper 004 on the two-link arm (step to pi/4, noise load); the gains the paper leaves free.
parameters:
  # lambda, phi and K1 play the same part as in the VSC: the same bounds (arm_vsc.yaml
  # says why each).
  controller.slope: {low: 1, high: 100}
  controller.boundary_layer: {low: 0.01, high: 2}
  controller.K1: {low: 0.1, high: 300}
  # k2 of the backstepping's second step (z2 = S decays at k2): from 1 (slower than the
  # surface) to 50 (a 20 ms time constant, 200 control periods); the untuned 10 inside.
  controller.k2: {low: 1, high: 50}
  # gamma of theta' = -gamma S zeta(S): the untuned 20 within a factor of 40 down and 5
  # up; beyond 100 one control period's update of theta exceeds the torque scale.
  controller.gamma: {low: 0.5, high: 100}
objective:           # the same as arm_vsc.yaml's (it says why each weight); the overshoot the paper
                     # compares is judged on the held-out runs, not tuned for
  terms:
    - {metric: outputs.x1.iae, weight: 1}
    - {metric: outputs.x2.iae, weight: 1}
    - {metric: control.isv, weight: 1.0e-5}
  failed: 1.0e6
  aggregate: mean
seeds: 4
held_out_seeds: 4
sampler: tpe
batch: 8
