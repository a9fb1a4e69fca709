# Paper 001 (Chiang & Yeh, FUZZ-IEEE 2014): hierarchical fuzzy sliding-mode control
# regulating the cart-pole to the origin under the paper's disturbances.
# Plant and settings: docs/models/cartpole.md §9.1, measured results §9.3; controller: docs/controllers/hierarchical_smc.md.
# The labels A1, A2, ... name readings of the papers: docs/models/cartpole.md §8 (the plant's) and
# docs/controllers/hierarchical_smc.md "Interpretations" (the controller's).
name: cartpole_hfsmc
description: >
  HFSMC of paper 001 on the MuJoCo cart-pole, from a pole 30 degrees off upright,
  with the paper's disturbances d1 = 1.5 x2^2, d2 = x1^2 x2 applied as body
  wrenches. a1 = -1.1: the printed +1.1 has unstable zero dynamics (docs/models/cartpole.md §6).
seed: 0

plant:
  model: cartpole          # models/cartpole.xml; m_c = 1, m_p = 0.05, l = 0.5, g = 9.8 are read from it

controller:
  type: hfsmc
  surface_slopes: [4, 1]   # c1 (pole), c2 (cart): s_i = e_dot_i + c_i e_i
  a1: -1.1                 # S = a1 s1 + s2; printed +1.1, sign corrected (docs/models/cartpole.md §6, A1)
  k: 10                    # k_2
  boundary_layer: 0.03     # eps of sat(S/eps), paper eq. (61)
  learning_rates: {f: 0.5, b: 0.5, rho: 0.5, w: 0.2}
  initial: {f: 0, b: 5, rho: 0, w: 0}
  bounds: {f: 1.0e4, b: 1.0e4, rho: 1.0e4, b_floor: 0.05, d_min: 0.2, w: 1.0e3, w_leak: 1}
  fuzzy:                   # six sets on each of the four inputs: 6^4 = 1296 rules (docs/controllers/hierarchical_smc.md "Fuzzy approximators")
    sets:
      - {type: sigmoid, center: -2, slope: -5}             # NB = 1/(1 + exp(5 (z + 2)))
      - {type: gaussian, center: -1.5, sigma: "1/sqrt(2)"} # NM = exp(-(z + 1.5)^2)  (A4)
      - {type: gaussian, center: -0.5, sigma: "1/sqrt(2)"} # NS
      - {type: gaussian, center: 0.5, sigma: "1/sqrt(2)"}  # PS
      - {type: gaussian, center: 1.5, sigma: "1/sqrt(2)"}  # PM
      - {type: sigmoid, center: 2, slope: 5}               # PB = 1/(1 + exp(-5 (z - 2)))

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
  role: proposed
  claims:
    - {metric: "status", equals: "ok", label: "all states converge under the disturbances", source: "text, Section IV"}
    - {metric: "outputs.x1.late_max_error", at_most: 0.01, unit: "rad", label: "pole angle at rest at the end (Fig. 1)", source: "Fig. 1"}
    - {metric: "outputs.x3.late_max_error", at_most: 0.05, unit: "m", label: "cart back at the origin (Fig. 2)", source: "Fig. 2"}
    - {metric: "control.max_abs", at_most: 50, unit: "N", label: "force within the axis of Fig. 5", source: "Fig. 5 (axis -30...50 N)"}
  interpretations:
    - "a1 = -1.1: the printed +1.1 gives the sliding manifold unstable zero dynamics on the printed plant (docs/models/cartpole.md §6, A1)"
    - "disturbances d1 = 1.5 x2^2, d2 = x1^2 x2 read from OCR-garbled text (A3)"
    - "NM..PM memberships read as Gaussians exp(-(z-c)^2) (A4)"
    - "|S| and |a1| in the adaptive laws of w_hat and theta_rho (A5, A6); projection bounds not printed (A7)"
    - "the guard D_hat <= -D_min (D_min = 0.2) is not in the paper and never acts in this scenario (A2)"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.13234540679828713, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.031136557860022784, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.4356672185572713, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.0632983803453663, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 46.076692252650304, rel_tolerance: 1.0e-6}
  - {metric: controller.transition_time, value: 0.825, rel_tolerance: 1.0e-6}
