# Paper 001's HFSMC on a standard model nobody here wrote: Gymnasium's inverted pendulum (inverted_pendulum.xml: masses from the geoms, a 0.6 m pole, damping 1 on
# both joints, the slide limited to +-1 m, the hinge to +-90 deg, a gear-100 motor with |ctrl| <= 3: +-300 N).
# The controller is scenarios/cartpole_hfsmc.yaml's, gains and all; the plant is the cart-pendulum family's
# analytic model read from the file (docs/models/families.md), in paper 001's coordinates (x1 pole angle from
# upright, x3 cart position). The motor's clamps and the joint limits are MuJoCo's: the run and its
# saturation line say what they do (docs/standard_models.md).
name: std_gym_inverted_pendulum_hfsmc
description: >
  HFSMC of paper 001 with the paper's gains on Gymnasium's inverted pendulum, from a pole 30
  degrees off upright under the paper's disturbances.
seed: 0

plant:
  model: {gymnasium: inverted_pendulum}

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

disturbances:
  - type: acceleration     # paper 001's d1 on the pole's angular acceleration, d2 on the cart's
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
  video: {enabled: true, fps: 30, width: 640, height: 360}

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: diverged}
  - {metric: diverged_at, value: 1.389, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.iae, value: 0.7086973013952591, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.6455291202847495, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 1.0376814619992316, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.835174855449813, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 3565162.1327607916, rel_tolerance: 1.0e-6}
  - {metric: control.max_applied, value: 300.0, rel_tolerance: 1.0e-6}
  - {metric: control.saturated_fraction, value: 0.4197264218862491, rel_tolerance: 1.0e-6}
