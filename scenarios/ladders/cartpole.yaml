# Robustness ladder of the cart-pole (papers 000 and 001; docs/ladder.md): from the scenario as
# published up to the sensors and the drive of a laboratory cart-pole (a rack- or belt-driven cart
# with rotary encoders on the drive pinion and on the pole's pivot). Joints: `slider` (the cart, m),
# `hinge` (the pole, rad); the input is the cart force u (N). Levels are cumulative.
name: cartpole
description: >
  Bench realism for the cart-pole: ideal, then sensor noise, then encoder quantisation with a
  filtered-derivative velocity, then a 2 ms measurement delay, then a 150 N force limit with a
  2 ms force lag.
model: cartpole
metric: {path: outputs.x1.iae, label: "pole angle x1: IAE [rad s]"}
levels:
  - name: ideal
    label: ideal
  - name: noise
    label: noise
    sensors: &noisy
      position:
        # 5e-4 rad: a third of one count of a 4096-count pivot encoder (2 pi / 4096 = 1.5e-3 rad), the
        # order of the electrical noise of an analogue pivot sensor read by a 12-bit converter.
        hinge: {noise: 5.0e-4}
        # 5e-5 m: about one step of a linear potentiometer over a 1 m track read by a 14-bit
        # converter (1 m / 16384 = 6e-5 m), the usual noise of such a reading.
        slider: {noise: 5.0e-5}
      velocity:
        source: measured              # a tachometer on each axis
        # 0.01 rad/s and 0.002 m/s: a DC tachometer's ripple, about 1 % of the pole's and the cart's
        # typical speeds in these runs (1 rad/s, 0.2 m/s).
        noise: {hinge: 0.01, slider: 0.002}
  - name: quantised
    label: noise + quantisation
    sensors: &quantised
      position:
        hinge: {noise: 5.0e-4, counts_per_revolution: 4096}   # a 1024-line quadrature encoder on the pivot
        # 1e-5 m: a 4096-count encoder on a 13 mm drive pinion (pi x 13 mm / 4096 = 9.97e-6 m).
        slider: {noise: 5.0e-5, resolution: 1.0e-5}
      velocity:
        # No tachometer: the velocities are the encoders' positions differentiated through a first-order
        # filter, as bench cart-poles do; 50 Hz passes the closed loop's few-hertz motion and cuts the
        # differentiated quantisation steps (1.5 rad/s per count at 1 kHz).
        source: filtered
        cutoff: 50
  - name: delayed
    label: + 2 ms delay
    # 2 control periods = 2 ms at the 1 kHz control rate: a USB data-acquisition card's read,
    # compute and write round trip (1-2 ms on a desktop operating system).
    sensors: &delayed {<<: *quantised, delay: 2}
  - name: limited
    label: + 150 N limit, 2 ms lag
    sensors: *delayed
    actuators:
      # 150 N: a drive sized for what the papers' controllers ask in their own runs (HFSMC 46 N, HSMC
      # 76 N, LQR 99 N, AFHSMC 138 N); only AFHTSMC's first 10 ms (191 N) goes beyond it.
      saturation: 150
      # 2 ms: a current-controlled servo amplifier whose current loop closes at 80 Hz
      # (tau = 1 / (2 pi 80 Hz) = 2.0 ms).
      lag: 0.002
breaks:
  above:
    # 1.5e4 N/s: a force swinging the whole +-150 N range 25 times a second (4 x 150 N x 25 Hz):
    # beyond the mechanical bandwidth of a belt or rack drive, which such a command wears out.
    control.total_variation_rate: 1.5e+4
