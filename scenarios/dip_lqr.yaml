# LQR baseline for the double inverted pendulum on a cart (paper 003's plant): the
# linear yardstick of the decoupled sliding-mode controllers on the same MuJoCo
# plant. Plant: docs/models/double_pendulum.md §2-§5; scenario docs/models/double_pendulum.md §9; controller: docs/controllers/linear.md.
name: dip_lqr
description: >
  LQR on the linearisation about upright (python-control), from pole angles
  10 deg / -5 deg, under d = 0.0873 sin t on both pole accelerations, applied to
  MuJoCo as body wrenches.
seed: 0

plant:
  model: double_pendulum_cart   # m_c = m1 = m2 = 1 kg, l1 = l2 = 1 m, g = 9.8 (docs/models/double_pendulum.md §3)

controller:
  type: lqr
  Q: [1000, 1, 1000, 1, 0.01, 0.01]   # x1 (pole 1), x2, x3 (pole 2, absolute), x4, x5 (cart), x6:
                                     # the angles weigh most, so the cart may move to cancel d
  R: 0.01

initial_state: ["10*pi/180", 0, "-5*pi/180", 0, 0, 0]

disturbances:
  - type: acceleration            # |d| <= 0.0873 rad/s^2 = 5 deg (docs/models/double_pendulum.md §8.8)
    d:
      d1: "0.0873*sin(t)"
      d2: "0.0873*sin(t)"

simulation:
  duration: 10
  timestep: 0.001
  integrator: RK4

limits:
  x1: "pi/2"
  x3: "pi/2"

metrics:
  settling_band: {x1: "pi/180", x3: "pi/180", x5: 0.05}

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.14309623796120097, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.034090501784873786, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.08623136023810885, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.01907295876299338, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.iae, value: 2.9713763253998566, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.rmse, value: 0.35612085552421563, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 220.6073172749364, rel_tolerance: 1.0e-6}
