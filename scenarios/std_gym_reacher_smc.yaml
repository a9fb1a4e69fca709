# Paper 002's classical SMC (the comparison controller) on a standard model nobody here wrote: Gymnasium's reacher (reacher.xml: two 0.1 m links of about 0.04 kg in a horizontal
# plane, armature 1 and damping 1 on both hinges, the elbow limited to +-3 rad, gear-200 motors with |ctrl| <= 1:
# +-200 N m; the target's two slides are passengers).
# The gains are scenarios/arm_smc.yaml's (not the masses it varies: the reacher is run as the file has it).
# The plant is the family's analytic model read from the file (docs/models/planar_arm.md), in the
# papers' coordinates; the motor's clamps and the joint limits are MuJoCo's: the run and its saturation line
# say what they do (docs/standard_models.md).
name: std_gym_reacher_smc
description: >
  Paper 002's classical SMC (the comparison controller) on Gymnasium's reacher, tracking paper 002's sines with its random
  elbow load.
seed: 0

plant:
  model: {gymnasium: reacher}

controller:
  type: smc
  c1: [40, 40]                 # s = e_dot + c1 e + c2 int e (paper eqs. 3, 12, 13)
  c2: [3, 3]
  mass_estimate: 5             # M_hat = 5 I (eq. 10)
  f_hat: printed               # 0.5 x' + [2, 1]: the mangled print's reading (A7); zero | nominal_model | half_model
  K: [70, 70]                  # "the largest gain before chattering"
  boundary_layer: 1            # Phi = 1 (A11)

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
  - {metric: outputs.x1.iae, value: 0.09839420926701947, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.06999581698066502, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.iae, value: 0.08097312190576478, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.rmse, value: 0.04802143137194345, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 932.3826583317466, rel_tolerance: 1.0e-6}
  - {metric: control.max_applied, value: 200.0, rel_tolerance: 1.0e-6}
  - {metric: control.saturated_fraction, value: 0.006233333333333333, rel_tolerance: 1.0e-6}
