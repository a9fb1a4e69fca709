# Paper 003's proposal on the double inverted pendulum: the TET2FNN with its robust
# compensator, tuned with the same objective and seeds as the decoupled SMC
# (dip_smc.yaml; docs/tuning.md, "Equal budgets").
#
# Paper 003's network and compensator values cannot hold the pendulum
# (docs/controllers/decoupled_smc.md §5, ambiguity 21); the shared surface stays as
# placed (dip_smc.yaml says why).
name: dip_tet2fnn
scenario: ../dip_tet2fnn.yaml
description: TET2FNN of paper 003 on the double pendulum (corrected summed surface); its learning rate and robust compensator.
parameters:
  # eta of every group's gradient step: the untuned 0.01 within a factor of 10 either
  # way; beyond 0.1 one sample's step moves the consequents by more than their scale.
  controller.network.learning_rate: {low: 0.001, high: 0.1}
  # Xi(0) of u_rc = Xi sat(s1/eps), N: the printed 0.5 N diverges (ambiguity 21), 5 N is
  # ten times it; 200 N is four times the untuned 50 (the untuned run peaks at 50 N).
  controller.compensator.initial: {low: 5, high: 200}
  # zeta of Xi' = zeta |s1|: the untuned 1 within a factor of 10 either way.
  controller.compensator.rate: {low: 0.1, high: 10}
  # eps of sat(s1/eps): as the SMC's phi (dip_smc.yaml), the untuned 1 inside.
  controller.compensator.boundary_layer: {low: 0.05, high: 5}
objective:           # the same as dip_smc.yaml's (it says why the weight)
  terms:
    - {metric: outputs.x1.rmse, weight: 1}
    - {metric: outputs.x3.rmse, weight: 1}
    - {metric: control.isv, weight: 1.0e-5}
  failed: 1.0e6
  aggregate: mean
seeds: 1
held_out_seeds: 1
sampler: tpe
batch: 8
