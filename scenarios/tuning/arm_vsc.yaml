# Paper 004's baseline on the two-link arm: the classical VSC, tuned as hard as FBSA-VSC.
#
# Paper 004 prints none of its gains (docs/controllers/vsc.md §5, interpretation A24);
# arm_fbsa_vsc.yaml tunes its rival with the same objective, seeds and shared bounds, so
# `fuzzy-sm compare arm_vsc arm_fbsa_vsc --tune arm_vsc arm_fbsa_vsc --budget N` is a
# comparison on equal budget (docs/tuning.md, "Equal budgets").
name: arm_vsc
scenario: ../arm_vsc.yaml
description: VSC of paper 004 on the two-link arm (step to pi/4, noise load); the gains the paper leaves free.
parameters:
  # lambda of S = e_dot + lambda e: an error time constant from 0.5 s (the step still
  # settles within the 3 s run) down to 25 ms (250 control periods, above the 10 ms
  # hold of the noise load); the untuned 10 sits inside.
  controller.slope: {low: 2, high: 40}
  # phi of sat(S/phi): 0.02 is ten times thinner than the untuned 0.2 (chattering against
  # the noise); 1 exceeds |S(0)| = lambda pi/4 for lambda < 1.3, a purely linear switching term.
  controller.boundary_layer: {low: 0.02, high: 1}
  # K1 sat(S/phi), N m: from 1 (far below the 30 untuned) to 200, the torque peak of the
  # untuned run (244 N m) being the scale of what the joints take.
  controller.K1: {low: 1, high: 200}
  # K2 S and K3 int S, N m per (rad/s) and per rad: the untuned 20 and 35 inside a
  # factor of 5-20 either way; K3 = 0 (no integral action) is allowed, hence linear.
  controller.K2: {low: 1, high: 100}
  controller.K3: {low: 0, high: 200, log: false}
# The paper compares the step's overshoot (16 % against none); the IAE keeps a slow,
# overshoot-free response from winning, and the ISV keeps gains from growing without
# bound. Weights: 1 % of overshoot counts as 0.01 rad s of IAE (the untuned VSC's
# 17 % then weighs 0.17 beside its IAE of 0.45 + 0.14); its ISV of 1.1e4 (N m)^2 s
# weighs 0.011.
objective:
  terms:
    - {metric: outputs.x1.iae, weight: 1}
    - {metric: outputs.x2.iae, weight: 1}
    - {metric: outputs.x1.overshoot, weight: 0.01}
    - {metric: outputs.x2.overshoot, weight: 0.01}
    - {metric: control.isv, weight: 1.0e-6}
  failed: 1.0e6
  aggregate: mean
seeds: 2             # the noise load differs per seed
held_out_seeds: 4
sampler: tpe
batch: 8
