# LQR baseline for the cart-pole, on paper 001's regulation task: the linear
# yardstick of HFSMC on the same MuJoCo plant, initial state and disturbances.
name: cartpole_lqr
description: >
  LQR on the linearisation about upright (python-control) regulating the
  cart-pole from a pole 30 degrees off upright, with paper 001's disturbances
  d1 = 1.5 x2^2, d2 = x1^2 x2 applied as body wrenches.
seed: 0

plant:
  model: cartpole

controller:
  type: lqr
  Q: [100, 1, 10, 1]       # x1 (pole angle), x2, x3 (cart), x4
  R: 0.01

initial_state: ["-pi/6", 0, 0, 0]   # x1 (pole angle), x2, x3 (cart), x4

# Regulation: every reference is 0 (omit `reference`).

disturbances:
  - type: acceleration     # d1 on the pole's angular acceleration, d2 on the cart's (A3)
    d:
      d1: "1.5*x2**2"
      d2: "x1**2*x2"

simulation:
  duration: 30
  timestep: 0.001
  control_period: 0.001
  integrator: RK4

limits:
  x1: "pi/2"               # a pole below the horizontal has fallen: the run ends as diverged

metrics:
  settling_band: {x1: 0.01, x3: 0.01}

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}
  plot: true
  csv: true

paper:
  id: "001"
  title: "Hierarchical Fuzzy Sliding-Mode Control for Uncertain Nonlinear Under-Actuated Systems"
  citation: "C.-C. Chiang and Y.-W. Yeh, FUZZ-IEEE 2014, Beijing"
  role: rival

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.133126035889836, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.027826917274289133, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.1940043104593997, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.02707708626277258, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 98.8776616528564, rel_tolerance: 1.0e-6}
