# Paper 003 (Pham & Mai 2026) as printed: the decoupled surface with the paper's switch
# between the cart and pole 2, its printed gains, from its printed initial state
# 60 / 10 degrees. This surface has zero dynamics with a root in the
# right half-plane in both modes (docs/controllers/decoupled_smc.md "The printed surface cannot stabilise"): the poles are
# expected to fall, and `fuzzy-sm run` reports it as diverged (exit code 3). That is
# the result, not an error.
name: dip_paper_dsmc
description: >
  Decoupled SMC on the paper's switched surface (printed gains, sigma = +1) from
  the printed 60 / 10 degrees, under d = 0.0873 sin t on both pole accelerations.
seed: 0

plant:
  model: double_pendulum_cart

controller:
  type: dsmc
  surface:
    kind: paper                # lambda = sigma sat(l) lambda_u, l = s_c/Phi_c if |s2| <= s_t else s2/Phi_2 (docs/controllers/decoupled_smc.md "As printed")
    c1: 5                      # the printed gains
    c2: 20
    c_cart: 0.6
    phi2: 25
    phi_cart: 5
    lambda_max: 0.547
    switch: 0.5                # s_t
    sign: 1                    # sigma, as printed
    lambda_dot: analytic
  K: 10                        # the reconstruction's runs of the printed surface (docs/controllers/decoupled_smc.md "The printed surface cannot stabilise")
  boundary_layer: 0.1

initial_state: ["60*pi/180", 0, "10*pi/180", 0, 0, 0]   # printed 60 and 10, read as degrees (ambiguity 11)

disturbances:
  - type: acceleration         # |d| <= 0.0873 = 5 degrees in rad, the printed bound (docs/models/double_pendulum.md §8.8)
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
  late_window: 2               # "settled": max(|x1|, |x3|) < 0.1 rad on [T-2, T] (docs/metrics.md §5.4)

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}

paper:
  id: "003"
  title: "Design of Decoupling Control Based TSK Fuzzy Brain-Imitated Neural Network for Underactuated Systems with Uncertainty"
  citation: "Pham and Mai, Mathematics 14(1):102, 2026"
  role: proposed
  as_printed: true
  claims:
    - {metric: "status", equals: "ok", label: "the poles are regulated from 60/10 degrees", source: "Figs. 5-8"}
  interpretations:
    - "the printed model's lost minus signs restored; point masses on massless rods, absolute pole angles (docs/models/double_pendulum.md §8, ambiguities 1-6)"
    - "the printed switched surface cannot stabilise the plant; a corrected summed surface with placed zeros is the project default (ambiguities 9, 10)"
    - "initial state 60/10 read as degrees and infeasible; the corrected runs start from 15/2.5 degrees (ambiguity 11)"
    - "d = 0.0873 sin t on both pole accelerations (ambiguity 12); T = 10 s, dt = 1 ms, RK4 (13)"
    - "TET2FNN inputs (s1, s2, s_cart) clipped to [-1, 1]; gradients derived from the forward pass; one update per sample (15-18, 22)"
    - "robust compensator Xi(0) = 50 N, zeta = 1, eps = 1: the printed 0.5 N cannot hold the pendulum (21)"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: diverged}
  - {metric: diverged_at, value: 0.347, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.iae, value: 0.2600351743939252, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.7881877690145971, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.iae, value: 0.23355136582702213, rel_tolerance: 1.0e-6}
  - {metric: outputs.x3.rmse, value: 0.836741215211571, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.iae, value: 0.3397388602734508, rel_tolerance: 1.0e-6}
  - {metric: outputs.x5.rmse, value: 1.1884575447432786, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 297.4092649242684, rel_tolerance: 1.0e-6}
