# Model-based baseline for paper 001: the same hierarchical layered law as HFSMC
# (docs/controllers/hierarchical_smc.md "The model-based baseline"), but with the plant's true f and b instead of learned
# fuzzy estimates, and a fixed switching gain. What HFSMC's learning can at best
# approach; compare with scenarios/cartpole_hfsmc.yaml.
name: cartpole_hsmc
description: >
  Model-based hierarchical SMC (true f, b) on the paper-001 regulation task, with
  the same surfaces, a1 = -1.1, k = 10 and disturbances as cartpole_hfsmc.
seed: 0

plant:
  model: cartpole

controller:
  type: hsmc
  surface_slopes: [4, 1]
  a1: -1.1
  k: 10
  switching_gain: 0.5      # eta of eta sat(S/eps): covers |a1 d1 + d2| near the origin
  boundary_layer: 0.03
  d_min: 0.2               # the true D = a1 b1 + b2 changes sign at |x1| = 52.7 deg (docs/models/cartpole.md §6)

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
  notes:
    - "cartpole_hsmc and cartpole_lqr are the project's model-based baselines on the same task; the paper has no rival"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.11530502414341127, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.02838089205755892, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.1744572810907379, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.03304285517888582, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 75.495921600368, rel_tolerance: 1.0e-6}
  - {metric: controller.transition_time, value: 0.395, rel_tolerance: 1.0e-6}
