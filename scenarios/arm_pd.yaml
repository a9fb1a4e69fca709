# Computed-torque PD baseline for the two-link arm, on paper 002's task (Sharkawy &
# Salman 2011): the linear yardstick of SMC and AFSMC on the same MuJoCo plant,
# with the paper's randomly varying link masses, friction and load torque.
# Plant and task: docs/models/two_link_arm.md §9.1; controller: docs/controllers/linear.md.
name: arm_pd
description: >
  Computed-torque PD with the nominal (mean) masses tracking x_d1 = 1.2 sin(pi t/2)
  and x_d2 = 1.6 sin(pi t), while MuJoCo's link masses jump randomly every
  millisecond (m1 in [2, 4] kg, m2 in [1, 4] kg), paper 002's friction acts on both
  joints and a random load T_d2 in [0, 7] N m acts on joint 2.
seed: 0

plant:
  model: two_link_arm          # l1 = 1 m, l2 = 0.7 m, friction F_d = diag(5 cos x1, 3 cos x2), F_s = (1.8, 1.2)

controller:
  type: computed_torque_pd
  kp: [2500, 2500]             # natural frequency 50 rad/s, critically damped: the 15 degree initial
  kd: [100, 100]               # error asks for kN m at t = 0, then tens of N m
  nominal: {link1_mass: 3, link2_mass: 2.5}   # the mean masses: the PD never sees the random ones

initial_state: ["pi/12", "pi/12", 0, 0]   # x1, x2, x1_dot, x2_dot: 15 degrees each, at rest

reference:
  x1: {type: sine, amplitude: 1.2, omega: "pi/2"}
  x2: {type: sine, amplitude: 1.6, omega: "pi"}

variations:                    # paper 002: m1 = 2 + 2 rand, m2 = 1 + 3 rand, redrawn every T_r = 1 ms (docs/models/two_link_arm.md §3)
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
  timestep: 0.0001             # dt = 1e-4 s (docs/models/two_link_arm.md §9.1)
  control_period: 0.0001
  integrator: RK4

metrics:
  settling_band: 0.02
  late_window: 2               # max |e| over t in [1, 3] s: tracking once the reaching phase is over

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}

paper:
  id: "002"
  title: "An Adaptive Fuzzy Sliding Mode Control Scheme for Robotic Systems"
  citation: "Sharkawy and Salman, Intelligent Control and Automation 2 (2011) 299-309"
  role: rival
  seeds: 10
  notes:
    - "arm_pd is the project's computed-torque PD on the same task, with the mean masses"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.015204886115048749, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.022914992465787203, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.iae, value: 0.024753633284752864, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.rmse, value: 0.02116286643858331, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 5085.06913238883, rel_tolerance: 1.0e-6}
