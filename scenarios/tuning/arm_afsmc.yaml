# Paper 002's proposal on the two-link arm: the AFSMC, tuned with the same objective,
# seeds and shared bounds as the classical SMC (arm_smc.yaml; docs/tuning.md, "Equal
# budgets").
#
# Paper 002 prints these gains (docs/controllers/arm_smc.md); the question is whether its
# ordering is the controllers' or the printed gains'.
name: arm_afsmc
scenario: ../arm_afsmc.yaml
description: AFSMC of paper 002 on the two-link arm (random masses, friction, load); its surface, layer and learning rates.
parameters:
  # c1, c2 and Phi: the same bounds as the SMC's (arm_smc.yaml says why each).
  controller.c1: {low: 5, high: 100}
  controller.c2: {low: 0.1, high: 30}
  controller.boundary_layer: {low: 0.1, high: 10}
  # alpha1 of theta' = -alpha1 s xi, per joint: the printed 15 and 1.5 within a factor of
  # 10 either way.
  controller.learning_rates.theta[0]: {low: 1.5, high: 150}
  controller.learning_rates.theta[1]: {low: 0.15, high: 15}
  # alpha2 of E' = -alpha2 |s|, per joint: the printed 45 and 6 within a factor of 10
  # either way.
  controller.learning_rates.E[0]: {low: 4.5, high: 450}
  controller.learning_rates.E[1]: {low: 0.6, high: 60}
objective:           # the same as arm_smc.yaml's (it says why the weight)
  terms:
    - {metric: outputs.x1.iae, weight: 1}
    - {metric: outputs.x2.iae, weight: 1}
    - {metric: control.isv, weight: 1.0e-6}
  failed: 1.0e6
  aggregate: mean
seeds: 2
held_out_seeds: 4
sampler: tpe
batch: 8
