# The bundled arm task (scenarios/arm_pd.yaml) under a controller of your own, from a plugin:
#   fuzzy-sm run docs/examples/my_controller.yaml --plugin docs/examples/my_controller.py
name: my_controller
description: >
  A fuzzy boundary-layer SMC from a plugin tracking x_d1 = 1.2 sin(pi t/2)
  and x_d2 = 1.6 sin(pi t), while MuJoCo's link masses jump randomly every
  millisecond (m1 in [2, 4] kg, m2 in [1, 4] kg), paper 002's friction acts on both
  joints and a random load T_d2 in [0, 7] N m acts on joint 2.
seed: 0

plant:
  model: two_link_arm          # l1 = 1 m, l2 = 0.7 m, friction F_d = diag(5 cos x1, 3 cos x2), F_s = (1.8, 1.2)

controller:
  type: boundary_layer_smc   # registered by docs/examples/my_controller.py (--plugin)
  lam: [20, 20]
  k: [40, 20]
  d: [200, 100]
  phi: 0.05

initial_state: ["pi/12", "pi/12", 0, 0]   # x1, x2, x1_dot, x2_dot: 15 degrees each, at rest

reference:
  x1: {type: sine, amplitude: 1.2, omega: "pi/2"}
  x2: {type: sine, amplitude: 1.6, omega: "pi"}

variations:                    # paper 002: m1 = 2 + 2 rand, m2 = 1 + 3 rand, redrawn every T_r = 1 ms
  - parameter: link1_mass
    value: {type: random_steps, low: 2, high: 4, period: 0.001}
  - parameter: link2_mass
    value: {type: random_steps, low: 1, high: 4, period: 0.001}

disturbances:
  - type: joint_torque         # paper 002's load T_d on joint 2
    name: load
    torque:
      j2: {type: random_steps, low: -7, high: 0, period: 0.001}

simulation:
  duration: 3
  timestep: 0.0001             # paper 002: dt = 1e-4 s
  control_period: 0.0001
  integrator: RK4

metrics:
  settling_band: 0.02
  late_window: 2               # max |e| over t in [1, 3] s: tracking once the reaching phase is over

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}
