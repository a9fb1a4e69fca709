# Paper 004's step on the two-link arm (docs/models/two_link_arm.md §9.2), classical VSC,
# without the noise load: the reference run whose control amplitude sizes the load
# of scenarios/arm_vsc.yaml and arm_fbsa_vsc.yaml ("40 % of the input amplitude").
name: arm_vsc_noiseless
description: >
  Classical VSC of paper 004 stepping the arm from rest at [0, 0] to [pi/4, pi/4]:
  nominal model with masses 20 % low, friction unknown to the controller, no noise.
seed: 0

plant:
  model: two_link_arm          # true masses m1 = 3, m2 = 2.5; paper 002's friction included (docs/models/two_link_arm.md §9.2)

controller:
  type: vsc
  slope: 10                    # lambda of S = e_dot + lambda e
  boundary_layer: 0.2          # phi
  K1: 30
  K2: 20
  K3: 35                       # chosen so the VSC shows the paper's order of overshoot (docs/controllers/vsc.md, A24)
  nominal: {link1_mass: 2.4, link2_mass: 2.0}   # D_hat, h_hat with masses 20 % low

initial_state: [0, 0, 0, 0]

reference:
  x1: {type: constant, value: "pi/4"}
  x2: {type: constant, value: "pi/4"}

simulation:
  duration: 3
  timestep: 0.0001
  integrator: RK4

metrics:
  settling_band: 0.01
  late_window: 1               # max |e| over the last second

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}

paper:
  id: "004"
  title: "Artificial Error Tuning Based on Design a Novel SISO Fuzzy Backstepping Adaptive Variable Structure Control"
  citation: "authors and venue unknown to us: cited by its title"
  system: two-link arm           # the claim checked on a second robot, paper 002's arm
  secondary: true
  role: rival
  notes:
    - "arm_vsc_noiseless is the undisturbed VSC whose torque sizes the noise load"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.4553708118448931, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.2632416084556054, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.iae, value: 0.1420236589333937, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.rmse, value: 0.13478278576527233, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 245.611989156555, rel_tolerance: 1.0e-6}
