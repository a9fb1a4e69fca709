# Paper 000 (Vaghei & Farshidianfar): adaptive fuzzy hierarchical *terminal* SMC,
# tracking sinusoids on the cart-pole for 100 s under a low- and a high-frequency
# disturbance. Compare scenarios/cartpole_afhsmc.yaml (the linear-surface AFHSMC).
# Plant and settings: docs/models/cartpole.md §9.2, measured results §9.3; controller: docs/controllers/hierarchical_smc.md.
# Most gains are not printed in the paper; the reconstruction's choices are used (A8).
# The labels A1, A2, ... name readings of the papers: docs/models/cartpole.md §8 (the plant's) and
# docs/controllers/hierarchical_smc.md "Interpretations" (the controller's).
name: cartpole_afhtsmc
description: >
  AFHTSMC of paper 000 on the MuJoCo cart-pole: terminal surfaces
  s_i = e_dot_i^(9/7) + c_i e_i, 2401 triangular fuzzy rules, references
  r1 = 5.5 deg sin t and r2 = sin t, disturbances injected as body wrenches.
seed: 0

plant:
  model: cartpole
  gravity: 9.806           # paper 000's g; m_c = 1, m_p = 0.05, l = 0.5 (L = 1 m, A10) from the model

controller:
  type: afhtsmc
  surface: {kind: terminal, p: 9, q: 7}   # s_i = e_dot_i^(9/7) + c_i e_i (paper 000 eq. (5))
  surface_slopes: [2, 1]   # c1 (pole), c2 (cart)
  a1: -1.1                 # not printed; mirrors paper 001 with the stable sign (docs/models/cartpole.md §6)
  k: 20                    # k_2: 10 diverges while f_hat is unlearned (A8)
  reaching_gain: 5         # k_s sat(s_i/eps) in u_eq_i, the paper's k sgn(s_i) (A16)
  boundary_layer: 0.03
  learning_rates: {f: 0.5, b: 0.5, rho: 0.5, w: 0.2}   # not printed (A8); gamma_w decides the ordering (docs/reproduction/000.md)
  initial: {f: 0, b: 5, rho: 0, w: 0}
  bounds:
    {f: 1.0e4, b: 1.0e4, rho: 1.0e4, b_floor: 0.05,
     d_min: 0.2,           # the guard D_hat <= -D_min: NOT in the paper, required (docs/controllers/hierarchical_smc.md "The denominator guard", A2)
     w: 1.0e3, w_leak: 1}  # N_w and delta_w of paper 000 eq. (19)
  fuzzy:                   # NB NM NS Z PS PM PB, triangles with 50 % overlap: 7^4 = 2401 rules (docs/controllers/hierarchical_smc.md "Fuzzy approximators")
    sets:
      - {type: triangular, center: -3, half_width: 1}
      - {type: triangular, center: -2, half_width: 1}
      - {type: triangular, center: -1, half_width: 1}
      - {type: triangular, center: 0, half_width: 1}
      - {type: triangular, center: 1, half_width: 1}
      - {type: triangular, center: 2, half_width: 1}
      - {type: triangular, center: 3, half_width: 1}
    range: [-3, 3]         # clip first: the outer sets act as shoulders and sum(xi) = 1 everywhere

initial_state: ["pi/6", 0, 0, 0]   # garbled in the OCR as "[pi/2] pi/6, 0, 0, 0" (A12)

reference:
  x1: {type: sine, amplitude: "5.5*pi/180", omega: 1}   # "5.5 sin(t) (degree)" (A14)
  x3: {type: sine, amplitude: 1, omega: 1}

disturbances:
  - type: acceleration
    d:
      d1: "0.75*x1**2*sin(sin(t)*x1*x3)"   # "low frequency" (A13)
      d2: "0.75*x3*x4*sin(100*t)"          # "high frequency"

simulation:
  duration: 100
  timestep: 0.001
  control_period: 0.001
  integrator: RK4

limits:
  x1: "pi/2"

metrics:
  settling_band: {x1: 0.01, x3: 0.02}
  transition_bands: [0.05, 0.01]   # "transition time" is not defined in the paper (A19)
  late_window: 10

outputs:
  video: {enabled: true, fps: 25, width: 640, height: 360, camera: side}

paper:
  id: "000"
  title: "Trajectory tracking of under-actuated nonlinear dynamic robots: adaptive fuzzy hierarchical terminal sliding-mode control"
  citation: "Y. Vaghei and A. Farshidianfar (received 2015)"
  role: proposed
  claims:
    - {metric: "controller.transition_time", value: 0.42, unit: "s", label: "transition time of S2", source: "text and Fig. 8"}
  interpretations:
    - "a1 = -1.1, k2 = 20, k_s = 5, learning rates 0.5 (gamma_w = 0.2), initial parameters and fuzzy ranges are not printed: the reconstruction's choices (docs/controllers/hierarchical_smc.md 'Parameters', A8)"
    - "the guard D_hat <= -D_min (D_min = 0.2) is not in the paper; both controllers diverge without it (A2)"
    - "learning laws only cited: paper 001's laws with the terminal factor phi = (9/7)|e_dot|^(2/7) (A9)"
    - "pole length L = 1 m (half-length 0.5), x(0) = (pi/6, 0, 0, 0), r1 = 5.5 deg sin t (A10, A12, A14)"
    - "transition time is not defined in the paper: last time |S2| > 0.05 (A19)"
  notes:
    - "the ordering of the two controllers rests on gains the paper does not print (gamma_w = 0.2 here); a robustness sweep maps where it holds"
  sweeps:                        # where the ordering holds over gamma_w and D_min (README, "Where paper 000's claim holds")
    - {file: ../sweeps/paper000_gamma_w.yaml, results: ../docs/sweeps/paper000_gamma_w}

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 1.3928827364149852, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.07614535768906723, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 2.3440895687410483, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.11288904537488258, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 191.2971370551422, rel_tolerance: 1.0e-6}
  - {metric: controller.transition_time, value: 4.184, rel_tolerance: 1.0e-6}
