# Paper 003's ablation: scenarios/dip_tet2fnn.yaml with the network switched off, the
# adaptive robust compensator alone. What does the TET2FNN add? (docs/controllers/decoupled_smc.md "The robust compensator")
# Plant and scenario: docs/models/double_pendulum.md §9.
# "Ambiguity N" names a reading of the paper: docs/models/double_pendulum.md §8 (the plant's) and
# docs/controllers/decoupled_smc.md "Interpretations" (the controllers').
name: dip_compensator_only
description: >
  The adaptive robust compensator alone (TET2FNN off) on the corrected surface, from 15 / 2.5 degrees, under
  d = 0.0873 sin t on both pole accelerations applied as body wrenches.
seed: 0

plant:
  model: double_pendulum_cart

controller:
  type: tet2fnn
  surface:
    kind: summed               # lambda = lambda_u sat(s2/Phi_2 + s_c/Phi_c): the correction (docs/controllers/decoupled_smc.md "The corrected surface")
    c1: 23                     # zeros placed at {-1, -1.5, -2, -3, -4}, rounded (ambiguity 10)
    c2: 4.2
    c_cart: 0.36
    phi2: 1.5
    phi_cart: 12
    lambda_max: 0.547
    lambda_dot: analytic       # the u-dependent lambda_dot solved exactly (docs/controllers/decoupled_smc.md "The decoupled surface")
  use_nn: false               # the ablation: the robust compensator alone
  network:
    preset: normalized         # the project's preset (docs/controllers/decoupled_smc.md "Parameter presets"); paper_table2 makes every membership ~0
    sets: 5                    # n_q per input; inputs (s1, s2, s_cart) clipped to [-1, 1] (ambiguity 15)
    learning_rate: 0.01        # every group, one gradient step per control sample (ambiguity 22)
  compensator:                 # u_rc = Xi sat(s1/eps), Xi' = zeta |s1| (docs/controllers/decoupled_smc.md "The robust compensator")
    initial: 50                # N; the printed 0.5 cannot hold the DIP (ambiguity 21)
    rate: 1.0
    boundary_layer: 1.0

initial_state: ["15*pi/180", 0, "2.5*pi/180", 0, 0, 0]

disturbances:
  - type: acceleration         # |d| <= 0.0873 = 5 degrees in rad, the printed bound (docs/models/double_pendulum.md §8.8)
    d:
      d1: "0.0873*sin(t)"
      d2: "0.0873*sin(t)"

simulation:
  duration: 10
  timestep: 0.001
  integrator: RK4

limits:
  x1: {bound: "pi/2", reason: fallen}
  x3: {bound: "pi/2", reason: fallen}

metrics:
  settling_band: {x1: 0.1, x3: 0.1, x5: 0.5}
  late_window: 2               # "settled": max(|x1|, |x3|) < 0.1 rad on [T-2, T] (docs/metrics.md §5.4)

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}

paper:
  id: "003"
  title: "Design of Decoupling Control Based TSK Fuzzy Brain-Imitated Neural Network for Underactuated Systems with Uncertainty"
  citation: "Pham and Mai, Mathematics 14(1):102, 2026"
  role: ablation

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.2937374708205125, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.04642318936570935, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.2142887766047129, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.02710782017999195, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.iae, value: 2.2662843059616185, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.rmse, value: 0.2670752543964772, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 50.25491015676278, rel_tolerance: 1.0e-6}
