# Robustness ladder of the double inverted pendulum on a cart (paper 003; docs/ladder.md), the
# cart-pole's bench with a second pivot encoder. Joints: `slider` (the cart, m), `hinge1` and
# `hinge2` (the lower pole, and the upper pole relative to it, rad); the input is the cart force
# u (N). Levels are cumulative.
name: double_pendulum_cart
description: >
  Bench realism for the double pendulum on a cart: ideal, then sensor noise, then encoder
  quantisation with a filtered-derivative velocity, then a 2 ms measurement delay, then a
  100 N force limit with a 2 ms force lag.
model: double_pendulum_cart
metric: {path: outputs.x1.iae, label: "lower pole angle x1: IAE [rad s]"}
levels:
  - name: ideal
    label: ideal
  - name: noise
    label: noise
    sensors:
      position:
        # 5e-4 rad: a third of one count of a 4096-count pivot encoder (2 pi / 4096 = 1.5e-3 rad),
        # the order of an analogue pivot sensor's noise through a 12-bit converter.
        hinge1: {noise: 5.0e-4}
        hinge2: {noise: 5.0e-4}
        # 5e-5 m: about one step of a linear potentiometer over a 1 m track and a 14-bit converter.
        slider: {noise: 5.0e-5}
      velocity:
        source: measured              # tachometers
        # about 1 % of the typical speeds of these runs (1 rad/s, 0.2 m/s): a DC tachometer's ripple
        noise: {hinge1: 0.01, hinge2: 0.01, slider: 0.002}
  - name: quantised
    label: noise + quantisation
    sensors: &quantised
      position:
        hinge1: {noise: 5.0e-4, counts_per_revolution: 4096}   # 1024-line quadrature encoders on both pivots
        hinge2: {noise: 5.0e-4, counts_per_revolution: 4096}
        # 1e-5 m: a 4096-count encoder on a 13 mm drive pinion (pi x 13 mm / 4096 = 9.97e-6 m).
        slider: {noise: 5.0e-5, resolution: 1.0e-5}
      velocity:
        source: filtered              # differentiated encoder positions through a 50 Hz first-order filter
        cutoff: 50
  - name: delayed
    label: + 2 ms delay
    # 2 control periods = 2 ms at 1 kHz: a USB data-acquisition round trip.
    sensors: &delayed {<<: *quantised, delay: 2}
  - name: limited
    label: + 100 N limit, 2 ms lag
    sensors: *delayed
    actuators:
      # 100 N: a drive sized for what the paper's controllers ask in their own runs (TET2FNN 50 N,
      # SMC 65 N, the compensator alone 50 N), with half as much again in reserve.
      saturation: 100
      lag: 0.002                      # a current loop closing at 80 Hz (tau = 1 / (2 pi 80 Hz))
breaks:
  above:
    # 1e4 N/s: the whole +-100 N range swung 25 times a second (4 x 100 N x 25 Hz), beyond a cart drive.
    control.total_variation_rate: 1.0e+4
