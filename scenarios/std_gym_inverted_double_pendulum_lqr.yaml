# LQR on the family plant's own linearisation about upright on a standard model nobody here wrote: Gymnasium's inverted double pendulum (inverted_double_pendulum.xml: masses from the geoms, two
# 0.6 m poles, joint damping 0.05, gravity with a 1e-5 m/s^2 component along the rail, the slide limited to
# +-1 m, a gear-500 motor with |ctrl| <= 1: +-500 N).
# Q and R are scenarios/dip_lqr.yaml's; A and B come from the family plant (Plant.linearize).
# The plant is the family's analytic model read from the file (docs/models/families.md), in the
# papers' coordinates; the motor's clamps and the joint limits are MuJoCo's: the run and its saturation line
# say what they do (docs/standard_models.md).
name: std_gym_inverted_double_pendulum_lqr
description: >
  LQR (dip_lqr.yaml's weights) on Gymnasium's inverted double pendulum, from link angles
  10 deg / -5 deg, under d = 0.0873 sin t on both links.
seed: 0

plant:
  model: {gymnasium: inverted_double_pendulum}

controller:
  type: lqr
  Q: [1000, 1, 1000, 1, 0.01, 0.01]   # x1 (pole 1), x2, x3 (pole 2, absolute), x4, x5 (cart), x6:
                                     # the angles weigh most, so the cart may move to cancel d
  R: 0.01

initial_state: ["10*pi/180", 0, "-5*pi/180", 0, 0, 0]   # x1 link 1 (absolute, from upright), x2, x3 link 2, x4, x5 cart, x6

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
  settling_band: {x1: "pi/180", x3: "pi/180", x5: 0.05}
  late_window: 2               # max |e| over t in [8, 10] s

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360}

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: diverged}
  - {metric: diverged_at, value: 2.861, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.iae, value: 0.46930764229578903, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.3365322567319392, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.45290629997523507, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.3515259884683504, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.iae, value: 1.7559067388446916, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.rmse, value: 0.7024250139506956, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 7532.558805046391, rel_tolerance: 1.0e-6}
  - {metric: control.max_applied, value: 500.0, rel_tolerance: 1.0e-6}
  - {metric: control.saturated_fraction, value: 0.19328905976931143, rel_tolerance: 1.0e-6}
