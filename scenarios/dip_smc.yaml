# Seed 003 (Pham & Mai 2026): the classical decoupled SMC comparison controller on the
# double inverted pendulum on a cart, with the project's corrected surface.
# Spec: ../shared/spec/double_pendulum.md §3 (3.2, 3.4, 3.5), §5, §6.
name: dip_smc
description: >
  Decoupled SMC (model-based f, b) on the corrected summed-saturation surface,
  from pole angles 15 / 2.5 degrees (the printed 60 / 10 scaled by 1/4: the printed
  state lies outside every basin found), under d = 0.0873 sin t on both pole
  accelerations applied as body wrenches.
seed: 0

plant:
  model: double_pendulum_cart

controller:
  type: dsmc
  surface:
    kind: summed               # lambda = lambda_u sat(s2/Phi_2 + s_c/Phi_c): the correction (spec §3.4)
    c1: 23                     # zeros placed at {-1, -1.5, -2, -3, -4}, rounded (ambiguity 10)
    c2: 4.2
    c_cart: 0.36
    phi2: 1.5
    phi_cart: 12
    lambda_max: 0.547
    lambda_dot: analytic       # the u-dependent lambda_dot solved exactly (spec §3.2)
  K: 20                        # not printed; holds K >> |1 - c1 G2| |d| ~ 0.65 (spec §3.5)
  boundary_layer: 0.5

initial_state: ["15*pi/180", 0, "2.5*pi/180", 0, 0, 0]

disturbances:
  - type: acceleration         # |d| <= 0.0873 = 5 degrees in rad, the printed bound (spec §5, ambiguity 12)
    d:
      d1: "0.0873*sin(t)"
      d2: "0.0873*sin(t)"

simulation:
  duration: 10
  timestep: 0.001
  integrator: RK4

limits:
  x1: {bound: "pi/2", reason: fallen}
  x3: {bound: "pi/2", reason: fallen}

metrics:
  settling_band: {x1: 0.1, x3: 0.1, x5: 0.5}
  late_window: 2               # "settled": max(|x1|, |x3|) < 0.1 rad on [T-2, T] (spec §5)

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}
