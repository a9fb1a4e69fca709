# Paper 003 (Pham & Mai 2026): the classical decoupled SMC comparison controller on the
# double inverted pendulum on a cart, with the project's corrected surface.
# Plant and scenario: docs/models/double_pendulum.md §9; controller: docs/controllers/decoupled_smc.md.
# "Ambiguity N" names a reading of the paper: docs/models/double_pendulum.md §8 (the plant's) and
# docs/controllers/decoupled_smc.md "Interpretations" (the controllers').
name: dip_smc
description: >
  Decoupled SMC (model-based f, b) on the corrected summed-saturation surface,
  from pole angles 15 / 2.5 degrees (the printed 60 / 10 scaled by 1/4: the printed
  state lies outside every basin found), under d = 0.0873 sin t on both pole
  accelerations applied as body wrenches.
seed: 0

plant:
  model: double_pendulum_cart

controller:
  type: dsmc
  surface:
    kind: summed               # lambda = lambda_u sat(s2/Phi_2 + s_c/Phi_c): the correction (docs/controllers/decoupled_smc.md "The corrected surface")
    c1: 23                     # zeros placed at {-1, -1.5, -2, -3, -4}, rounded (ambiguity 10)
    c2: 4.2
    c_cart: 0.36
    phi2: 1.5
    phi_cart: 12
    lambda_max: 0.547
    lambda_dot: analytic       # the u-dependent lambda_dot solved exactly (docs/controllers/decoupled_smc.md "The decoupled surface")
  K: 20                        # not printed; holds K >> |1 - c1 G2| |d| ~ 0.65 (docs/controllers/decoupled_smc.md "Decoupled SMC")
  boundary_layer: 0.5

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
  role: comparison
  claims:
    - {metric: "outputs.x1.rmse", value: 0.311, unit: "rad", label: "RMSE1", source: "Table 3"}
    - {metric: "outputs.x3.rmse", value: 0.3637, unit: "rad", label: "RMSE2", source: "Table 3"}
  interpretations:
    - "the printed model's lost minus signs restored; point masses on massless rods, absolute pole angles (docs/models/double_pendulum.md §8, ambiguities 1-6)"
    - "the printed switched surface cannot stabilise the plant; a corrected summed surface with placed zeros is the project default (ambiguities 9, 10)"
    - "initial state 60/10 read as degrees and infeasible; the corrected runs start from 15/2.5 degrees (ambiguity 11)"
    - "d = 0.0873 sin t on both pole accelerations (ambiguity 12); T = 10 s, dt = 1 ms, RK4 (13)"
    - "TET2FNN inputs (s1, s2, s_cart) clipped to [-1, 1]; gradients derived from the forward pass; one update per sample (15-18, 22)"
    - "robust compensator Xi(0) = 50 N, zeta = 1, eps = 1: the printed 0.5 N cannot hold the pendulum (21)"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.3716357571156581, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.05764884340860441, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.2763179368621671, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.03638608847402514, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.iae, value: 2.5389158966952126, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.rmse, value: 0.2950223302435517, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 65.37660979309958, rel_tolerance: 1.0e-6}
