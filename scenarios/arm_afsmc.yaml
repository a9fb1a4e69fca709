# Seed 002 (Sharkawy & Salman 2011): adaptive fuzzy sliding-mode control of the
# two-link arm, model-free, with the paper's randomly varying link masses, friction
# and load. Spec: ../shared/spec/arm_and_continuum.md §1-§4. Compare scenarios/arm_smc.yaml.
name: arm_afsmc
description: >
  AFSMC of seed 002: per joint a one-input fuzzy system on s (two Gaussians),
  adaptive consequents theta and bound E; no model knowledge. Tracks
  x_d1 = 1.2 sin(pi t/2), x_d2 = 1.6 sin(pi t) while MuJoCo's masses jump every
  millisecond, friction acts and a random load loads joint 2.
seed: 0

plant:
  model: two_link_arm

controller:
  type: afsmc
  c1: [40, 40]
  c2: [3, 3]
  boundary_layer: 1
  universe: 20                 # sets at +-20 (the s range of Fig. 8), crossing at 0.5 (A9)
  learning_rates: {theta: [15, 1.5], E: [45, 6]}   # alpha1, alpha2
  initial: {theta: 0, E: [-300, -100]}            # E_hat(0) as printed

initial_state: ["pi/12", "pi/12", 0, 0]   # x1, x2, x1_dot, x2_dot: 15 degrees each, at rest

reference:
  x1: {type: sine, amplitude: 1.2, omega: "pi/2"}
  x2: {type: sine, amplitude: 1.6, omega: "pi"}

variations:                    # seed 002: m1 = 2 + 2 rand, m2 = 1 + 3 rand, redrawn every T_r = 1 ms (spec §1.3)
  - parameter: link1_mass
    value: {type: random_steps, low: 2, high: 4, period: 0.001}
  - parameter: link2_mass
    value: {type: random_steps, low: 1, high: 4, period: 0.001}

disturbances:
  - type: joint_torque         # T_d = [0, 7 rand] sits with G on the left of eq. (1): it loads joint 2
    name: load
    torque:
      j2: {type: random_steps, low: -7, high: 0, period: 0.001}

simulation:
  duration: 3
  timestep: 0.0001             # spec §0: dt = 1e-4 s
  control_period: 0.0001
  integrator: RK4

metrics:
  settling_band: 0.02
  late_window: 2               # max |e| over t in [1, 3] s: tracking once the reaching phase is over

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}
