# The paper-001 cart-pole task of scenarios/cartpole_hfsmc.yaml under a super-twisting controller from a plugin:
#   fuzzy-sm run docs/examples/super_twisting.yaml --plugin docs/examples/super_twisting.py
# Its law has a compiled step, so the run takes the compiled closed loop (run.json: engine.path "compiled").
name: super_twisting
description: >
  A super-twisting SMC (a plugin with a compiled step) on the MuJoCo cart-pole, from a pole
  30 degrees off upright, with paper 001's disturbances d1 = 1.5 x2^2, d2 = x1^2 x2 applied as
  body wrenches; the surfaces of cartpole_hfsmc (c1 = 4, c2 = 1, a1 = -1.1).
seed: 0

plant:
  model: cartpole

controller:
  type: super_twisting     # registered by docs/examples/super_twisting.py (--plugin)
  surface_slopes: [4, 1]   # c1 (pole), c2 (cart): s_i = c_i e_i + e_dot_i
  a1: -1.1                 # S = a1 s1 + s2, as cartpole_hfsmc
  k1: 40                   # u = -k1 sqrt(|S|) sign(S) + v
  k2: 100                  # v' = -k2 sign(S)
  direction: -1            # the sign of dS/du = a1 b1 + b2, negative near upright (docs/models/cartpole.md §6)

initial_state: ["-pi/6", 0, 0, 0]   # x1 (pole angle), x2, x3 (cart), x4

disturbances:
  - type: acceleration     # d1 on the pole's angular acceleration, d2 on the cart's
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
  video: {enabled: false}
