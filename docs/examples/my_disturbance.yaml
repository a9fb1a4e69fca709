# The bundled cart-pole task of scenarios/cartpole_hfsmc.yaml under a disturbance of your own, from a plugin:
#   fuzzy-sm run docs/examples/my_disturbance.yaml --plugin docs/examples/my_disturbance.py
name: my_disturbance
description: >
  HFSMC of paper 001 on the MuJoCo cart-pole, from a pole 30 degrees off upright,
  while a plugin's sine_push shakes the cart with 0.5 N at 1 Hz.
seed: 0

plant:
  model: cartpole

controller:
  type: hfsmc
  surface_slopes: [4, 1]
  a1: -1.1
  k: 10
  boundary_layer: 0.03
  learning_rates: {f: 0.5, b: 0.5, rho: 0.5, w: 0.2}
  initial: {f: 0, b: 5, rho: 0, w: 0}
  bounds: {f: 1.0e4, b: 1.0e4, rho: 1.0e4, b_floor: 0.05, d_min: 0.2, w: 1.0e3, w_leak: 1}
  fuzzy:
    sets:
      - {type: sigmoid, center: -2, slope: -5}
      - {type: gaussian, center: -1.5, sigma: "1/sqrt(2)"}
      - {type: gaussian, center: -0.5, sigma: "1/sqrt(2)"}
      - {type: gaussian, center: 0.5, sigma: "1/sqrt(2)"}
      - {type: gaussian, center: 1.5, sigma: "1/sqrt(2)"}
      - {type: sigmoid, center: 2, slope: 5}

initial_state: ["-pi/6", 0, 0, 0]

disturbances:
  - type: sine_push          # registered by docs/examples/my_disturbance.py (--plugin)
    body: cart
    amplitude: 0.5           # N
    frequency: 1.0           # Hz

simulation:
  duration: 10
  timestep: 0.001

limits:
  x1: "pi/2"

outputs:
  video: {enabled: false}
