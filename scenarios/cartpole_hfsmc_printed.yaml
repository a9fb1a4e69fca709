# Paper 001 exactly as printed: a1 = +1.1. With the printed plant every a1 > 0 gives
# the sliding manifold unstable zero dynamics (docs/models/cartpole.md §6): this run is
# expected to diverge (the pole falls within the first second, docs/models/cartpole.md §9.3), and `fuzzy-sm run`
# exits with code 3, keeping the partial outputs.
# Plant and settings: docs/models/cartpole.md §9.1; controller: docs/controllers/hierarchical_smc.md.
# The labels A1, A2, ... name readings of the papers: docs/models/cartpole.md §8 (the plant's) and
# docs/controllers/hierarchical_smc.md "Interpretations" (the controller's).
name: cartpole_hfsmc_printed
description: >
  HFSMC of paper 001 with the printed hierarchy coefficient a1 = +1.1, which
  diverges in physics; compare scenarios/cartpole_hfsmc.yaml (a1 = -1.1).
seed: 0

plant:
  model: cartpole          # models/cartpole.xml; m_c = 1, m_p = 0.05, l = 0.5, g = 9.8 are read from it

controller:
  type: hfsmc
  surface_slopes: [4, 1]   # c1 (pole), c2 (cart): s_i = e_dot_i + c_i e_i
  a1: 1.1                  # as printed in paper 001: unstable zero dynamics, diverges (docs/models/cartpole.md §6)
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
  as_printed: true
  claims:
    - {metric: "status", equals: "ok", label: "all states converge (as printed)", source: "text, Section IV"}
  interpretations:
    - "a1 = -1.1: the printed +1.1 gives the sliding manifold unstable zero dynamics on the printed plant (docs/models/cartpole.md §6, A1)"
    - "disturbances d1 = 1.5 x2^2, d2 = x1^2 x2 read from OCR-garbled text (A3)"
    - "NM..PM memberships read as Gaussians exp(-(z-c)^2) (A4)"
    - "|S| and |a1| in the adaptive laws of w_hat and theta_rho (A5, A6); projection bounds not printed (A7)"
    - "the guard D_hat <= -D_min (D_min = 0.2) is not in the paper and never acts in this scenario (A2)"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: diverged}
  - {metric: diverged_at, value: 0.745, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.iae, value: 0.6584035444428967, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.938867141278475, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.17734728051775414, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.32619145179510245, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 8.28371969062848, rel_tolerance: 1.0e-6}
  - {metric: controller.transition_time, value: null}
