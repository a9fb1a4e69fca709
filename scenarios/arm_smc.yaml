# Paper 002 (Sharkawy & Salman 2011): the classical SMC comparison controller on the
# two-link arm, with the paper's randomly varying link masses, friction and load.
# Plant and task: docs/models/two_link_arm.md §9.1; controller: docs/controllers/arm_smc.md. Compare scenarios/arm_afsmc.yaml.
# The labels A1, A2, ... name readings of the paper: docs/models/two_link_arm.md §8 (the plant's) and
# docs/controllers/arm_smc.md "Interpretations" (the controllers').
name: arm_smc
description: >
  Classical SMC of paper 002: integral sliding surface, equivalent control with
  M_hat = 5 I and the printed crude f_hat = 0.5 x' + [2, 1], hitting gain K = 70.
  Tracks x_d1 = 1.2 sin(pi t/2), x_d2 = 1.6 sin(pi t) while MuJoCo's masses jump
  every millisecond, friction acts and a random load loads joint 2.
seed: 0

plant:
  model: two_link_arm          # l1 = 1 m, l2 = 0.7 m, friction F_d = diag(5 cos x1, 3 cos x2), F_s = (1.8, 1.2)

controller:
  type: smc
  c1: [40, 40]                 # s = e_dot + c1 e + c2 int e (paper eqs. 3, 12, 13)
  c2: [3, 3]
  mass_estimate: 5             # M_hat = 5 I (eq. 10)
  f_hat: printed               # 0.5 x' + [2, 1]: the mangled print's reading (A7); zero | nominal_model | half_model
  K: [70, 70]                  # "the largest gain before chattering"
  boundary_layer: 1            # Phi = 1 (A11)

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
  role: comparison
  seeds: 10
  claims:
    - {metric: "outputs.x1.iae", value: 2.86, scale: 0.01, unit: "rad s", label: "IAE joint 1", source: "Table 1"}
    - {metric: "outputs.x2.iae", value: 4.26, scale: 0.01, unit: "rad s", label: "IAE joint 2", source: "Table 1"}
    - {metric: "outputs.x1.itae", value: 1.62, scale: 0.01, unit: "rad s^2", label: "ITAE joint 1", source: "Table 1"}
    - {metric: "outputs.x2.itae", value: 2, scale: 0.01, unit: "rad s^2", label: "ITAE joint 2", source: "Table 1"}
    - {metric: "control.tau1.isv", value: 2.41, scale: 10000.0, unit: "(N m)^2 s", label: "ISV joint 1", source: "Table 1"}
    - {metric: "control.tau2.isv", value: 0.37, scale: 10000.0, unit: "(N m)^2 s", label: "ISV joint 2", source: "Table 1"}
  interpretations:
    - "masses m1 = 2 + 2 rand, m2 = 1 + 3 rand and T_d2 = 7 rand redrawn every 1 ms (docs/models/two_link_arm.md §3, A5, A6)"
    - "error sign e = x - x_d; the AFSMC laws' signs follow from the paper's Lyapunov function (A4, A10)"
    - "SMC f_hat = 0.5 x' + [2, 1] read from a mangled print (A7)"
    - "AFSMC fuzzy sets: two Gaussians at +-20 crossing at 0.5 (A9); boundary layer Phi = 1 (A11)"
    - "Table 1's scale factors read as value = printed x factor (A12); ITAE in rad s^2 (A13)"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.05990753977553057, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.03815325359515287, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.iae, value: 0.09009718260842012, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.rmse, value: 0.05316915781366506, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 932.3826583317466, rel_tolerance: 1.0e-6}
