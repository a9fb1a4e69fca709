# Paper 002's comparison on the two-link arm: the classical SMC, tuned as hard as the
# AFSMC (arm_afsmc.yaml: the same objective, seeds and shared bounds; docs/tuning.md,
# "Equal budgets").
#
# Paper 002 prints these gains (c1 = 40, c2 = 3, K = 70 "the largest gain before
# chattering", Phi = 1; docs/controllers/arm_smc.md); tuning asks whether its ordering is
# the controllers' or the printed gains'. The model knowledge (M_hat, f_hat) stays as printed.
name: arm_smc
scenario: ../arm_smc.yaml
description: Classical SMC of paper 002 on the two-link arm (random masses, friction, load); its surface, hitting gains and layer.
parameters:
  # c1, c2 of s = e_dot + c1 e + c2 int e, both joints alike (shared with the AFSMC): the
  # printed 40 and 3 within a factor of 8 and 30 either way; c1 above 100 puts the error
  # dynamics' pole past 100 rad/s, within a decade of the masses' 1 kHz redraws.
  controller.c1: {low: 5, high: 100}
  controller.c2: {low: 0.1, high: 30}
  # Phi of sat(s/Phi): the printed 1 within a factor of 10 either way.
  controller.boundary_layer: {low: 0.1, high: 10}
  # K per joint, N m: the printed 70 within a factor of 14 down and 4 up; the load on
  # joint 2 reaches 7 N m and the friction 5 + 1.8 N m, so 5 is the smallest gain that
  # can still dominate them.
  controller.K[0]: {low: 5, high: 300}
  controller.K[1]: {low: 5, high: 300}
# The paper compares IAE, ITAE and ISV per joint (its Table 1); the IAE of both joints
# plus the ISV (weight 1e-6: the untuned SMC's 1.4e4 (N m)^2 s weighs 0.014 beside IAEs
# of 0.06 and 0.09) measure the same trade-off in one number.
objective:
  terms:
    - {metric: outputs.x1.iae, weight: 1}
    - {metric: outputs.x2.iae, weight: 1}
    - {metric: control.isv, weight: 1.0e-6}
  failed: 1.0e6
  aggregate: mean
seeds: 2             # the masses and the load are redrawn per seed
held_out_seeds: 4
sampler: tpe
batch: 8
