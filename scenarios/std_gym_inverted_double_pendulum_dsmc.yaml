# Paper 003's decoupled SMC (the corrected summed-saturation surface) on a standard model nobody here wrote: Gymnasium's inverted double pendulum (inverted_double_pendulum.xml: masses from the geoms, two
# 0.6 m poles, joint damping 0.05, gravity with a 1e-5 m/s^2 component along the rail, the slide limited to
# +-1 m, a gear-500 motor with |ctrl| <= 1: +-500 N).
# The gains are scenarios/dip_smc.yaml's; f and b come from the family plant (control_affine).
# The plant is the family's analytic model read from the file (docs/models/families.md), in the
# papers' coordinates; the motor's clamps and the joint limits are MuJoCo's: the run and its saturation line
# say what they do (docs/standard_models.md).
name: std_gym_inverted_double_pendulum_dsmc
description: >
  Paper 003's decoupled SMC on the corrected surface (dip_smc.yaml's gains) on Gymnasium's
  inverted double pendulum, from link angles 15 / 2.5 degrees, under d = 0.0873 sin t on both links.
seed: 0

plant:
  model: {gymnasium: inverted_double_pendulum}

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

initial_state: ["15*pi/180", 0, "2.5*pi/180", 0, 0, 0]   # dip_smc.yaml's

disturbances:
  - type: acceleration     # d = 0.0873 sin t on both links' absolute angular accelerations, as in dip_lqr.yaml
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
  late_window: 2               # max |e| over t in [8, 10] s

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360}

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.22580532763973918, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.04693558621994326, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.15306731723803682, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.023884265353276236, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.iae, value: 1.4265307371336045, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.rmse, value: 0.1700070005072491, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 329.9695037783703, rel_tolerance: 1.0e-6}
  - {metric: control.max_applied, value: 329.9695037783703, rel_tolerance: 1.0e-6}
  - {metric: control.saturated_fraction, value: 0.0, rel_tolerance: 1.0e-6}
