# Paper 002's adaptive fuzzy SMC on a standard model nobody here wrote: Gymnasium's reacher (reacher.xml: two 0.1 m links of about 0.04 kg in a horizontal
# plane, armature 1 and damping 1 on both hinges, the elbow limited to +-3 rad, gear-200 motors with |ctrl| <= 1:
# +-200 N m; the target's two slides are passengers).
# The gains are scenarios/arm_afsmc.yaml's (not the masses it varies: the reacher is run as the file has it).
# The plant is the family's analytic model read from the file (docs/models/planar_arm.md), in the
# papers' coordinates; the motor's clamps and the joint limits are MuJoCo's: the run and its saturation line
# say what they do (docs/standard_models.md).
name: std_gym_reacher_afsmc
description: >
  Paper 002's adaptive fuzzy SMC on Gymnasium's reacher, tracking paper 002's sines with its random
  elbow load.
seed: 0

plant:
  model: {gymnasium: reacher}

controller:
  type: afsmc
  c1: [40, 40]
  c2: [3, 3]
  boundary_layer: 1
  universe: 20                 # sets at +-20 (the s range of Fig. 8), crossing at 0.5 (A9)
  learning_rates: {theta: [15, 1.5], E: [45, 6]}   # alpha1, alpha2
  initial: {theta: 0, E: [-300, -100]}            # E_hat(0) as printed

initial_state: ["pi/12", "pi/12", 0, 0]   # x1 shoulder, x2 elbow, rates: 15 degrees each, at rest (paper 002)

reference:                       # paper 002's task: x_d1 = 1.2 sin(pi t/2), x_d2 = 1.6 sin(pi t) (inside the elbow's +-3 rad)
  x1: {type: sine, amplitude: 1.2, omega: "pi/2"}
  x2: {type: sine, amplitude: 1.6, omega: "pi"}

disturbances:
  - type: joint_torque           # paper 002's random load T_d2 = -7 rand on the elbow
    name: load
    torque:
      joint1: {type: random_steps, low: -7, high: 0, period: 0.001}

simulation:
  duration: 3
  timestep: 0.0001
  control_period: 0.0001
  integrator: RK4

metrics:
  settling_band: 0.02
  late_window: 2               # max |e| over t in [1, 3] s

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360}

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.010252716384279152, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.022129697486282605, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.iae, value: 0.016798535679488885, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.rmse, value: 0.020478931717952037, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 305.71687864526683, rel_tolerance: 1.0e-6}
  - {metric: control.max_applied, value: 200.0, rel_tolerance: 1.0e-6}
  - {metric: control.saturated_fraction, value: 0.008866666666666667, rel_tolerance: 1.0e-6}
