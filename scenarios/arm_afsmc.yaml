# Paper 002 (Sharkawy & Salman 2011): adaptive fuzzy sliding-mode control of the
# two-link arm, model-free, with the paper's randomly varying link masses, friction
# and load. Plant and task: docs/models/two_link_arm.md §9.1; controller: docs/controllers/arm_smc.md. Compare scenarios/arm_smc.yaml.
# The labels A1, A2, ... name readings of the paper: docs/models/two_link_arm.md §8 (the plant's) and
# docs/controllers/arm_smc.md "Interpretations" (the controllers').
name: arm_afsmc
description: >
  AFSMC of paper 002: per joint a one-input fuzzy system on s (two Gaussians),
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
  role: proposed
  seeds: 10
  claims:
    - {metric: "outputs.x1.iae", value: 2.8, scale: 0.01, unit: "rad s", label: "IAE joint 1", source: "Table 1"}
    - {metric: "outputs.x2.iae", value: 2.92, scale: 0.01, unit: "rad s", label: "IAE joint 2", source: "Table 1"}
    - {metric: "outputs.x1.itae", value: 1.6, scale: 0.01, unit: "rad s^2", label: "ITAE joint 1", source: "Table 1"}
    - {metric: "outputs.x2.itae", value: 1.2, scale: 0.01, unit: "rad s^2", label: "ITAE joint 2", source: "Table 1"}
    - {metric: "control.tau1.isv", value: 1.447, scale: 10000.0, unit: "(N m)^2 s", label: "ISV joint 1", source: "Table 1"}
    - {metric: "control.tau2.isv", value: 0.15, scale: 10000.0, unit: "(N m)^2 s", label: "ISV joint 2", source: "Table 1"}
  interpretations:
    - "masses m1 = 2 + 2 rand, m2 = 1 + 3 rand and T_d2 = 7 rand redrawn every 1 ms (docs/models/two_link_arm.md §3, A5, A6)"
    - "error sign e = x - x_d; the AFSMC laws' signs follow from the paper's Lyapunov function (A4, A10)"
    - "SMC f_hat = 0.5 x' + [2, 1] read from a mangled print (A7)"
    - "AFSMC fuzzy sets: two Gaussians at +-20 crossing at 0.5 (A9); boundary layer Phi = 1 (A11)"
    - "Table 1's scale factors read as value = printed x factor (A12); ITAE in rad s^2 (A13)"
  notes:
    - "the paper's numbers vary from run to run (random signals): ours are mean +- std over seeds 0-9"
    - "the AFSMC row of Table 1 appears unreachable on the printed plant: by the reconstruction's estimate, perfect tracking alone needs about the printed ISV of joint 2 (docs/controllers/arm_smc.md 'Results and tests')"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.05242818910909369, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.054375410098839505, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.iae, value: 0.06395871304381023, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.rmse, value: 0.05317161289419566, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 388.0586143749173, rel_tolerance: 1.0e-6}
