# Paper 003's comparison on the double inverted pendulum: the decoupled SMC on the
# corrected surface, tuned as hard as the TET2FNN (dip_tet2fnn.yaml: the same objective
# and seeds; docs/tuning.md, "Equal budgets").
#
# The surface's zeros are placed, not printed, and shared by both controllers (they
# define the task's sliding dynamics, docs/controllers/decoupled_smc.md "The corrected
# surface"): what is tuned is each controller's own robust term.
name: dip_smc
scenario: ../dip_smc.yaml
description: Decoupled SMC of paper 003 on the double pendulum (corrected summed surface); its unprinted switching gain and layer.
parameters:
  # K of K sat(s1/phi), N: not printed (docs/controllers/decoupled_smc.md §4); it must
  # exceed |1 - c1 G2| |d| ~ 0.65, so 2 keeps a threefold margin; 200 is ten times the
  # untuned 20 and three times the untuned run's peak force (65 N).
  controller.K: {low: 2, high: 200}
  # phi of sat(s1/phi): not printed; the untuned 0.5 within a factor of 10 either way.
  controller.boundary_layer: {low: 0.05, high: 5}
# The paper compares the poles' RMSE (its Table 3: RMSE1, RMSE2); the ISV keeps the gain
# from growing without bound. Weight: the untuned ISV of 200 N^2 s weighs 0.002 beside
# RMSEs of 0.06 and 0.04 rad.
objective:
  terms:
    - {metric: outputs.x1.rmse, weight: 1}
    - {metric: outputs.x3.rmse, weight: 1}
    - {metric: control.isv, weight: 1.0e-5}
  failed: 1.0e6
  aggregate: mean
seeds: 1             # deterministic: the disturbance is a fixed sine
held_out_seeds: 1
sampler: tpe
batch: 8
