# Robustness ladder of the three-module planar continuum robot (paper 004; docs/ladder.md): from the
# scenario as published up to a bench robot's module sensors and tendon drives. Joints `s1`, `s2`,
# `s3` (module lengths, m) and `th1`, `th2`, `th3` (bending angles, rad); inputs u1 ... u6, the six
# actuator forces (N). The robot is controlled at 10 kHz. Levels are cumulative.
name: continuum3
description: >
  Bench realism for the continuum robot: ideal, then sensor noise, then encoder quantisation
  with a filtered-derivative velocity, then a 2 ms measurement delay, then a 150 N force limit
  with a 75 kN/s slew limit.
model: continuum3
metric: {path: outputs.theta1.iae, label: "bending angle theta1: IAE [rad s]"}
levels:
  - name: ideal
    label: ideal
  - name: noise
    label: noise
    sensors:
      position:
        # 1e-5 m: a draw-wire length sensor's noise (about one step of its 10 um encoder).
        s1: {noise: 1.0e-5}
        s2: {noise: 1.0e-5}
        s3: {noise: 1.0e-5}
        # 5e-4 rad: a third of a count of a 12-bit magnetic angle encoder (2 pi / 4096 = 1.5e-3 rad).
        th1: {noise: 5.0e-4}
        th2: {noise: 5.0e-4}
        th3: {noise: 5.0e-4}
      velocity:
        source: measured
        # about 1 % of the typical speeds of these runs (0.05 m/s, 0.5 rad/s)
        noise: {s1: 5.0e-4, s2: 5.0e-4, s3: 5.0e-4, th1: 0.005, th2: 0.005, th3: 0.005}
  - name: quantised
    label: noise + quantisation
    sensors: &quantised
      position:
        s1: {noise: 1.0e-5, resolution: 1.0e-5}     # 10 um draw-wire encoders
        s2: {noise: 1.0e-5, resolution: 1.0e-5}
        s3: {noise: 1.0e-5, resolution: 1.0e-5}
        th1: {noise: 5.0e-4, counts_per_revolution: 4096}   # 12-bit magnetic angle encoders
        th2: {noise: 5.0e-4, counts_per_revolution: 4096}
        th3: {noise: 5.0e-4, counts_per_revolution: 4096}
      velocity:
        source: filtered              # differentiated positions through a 50 Hz first-order filter
        cutoff: 50
  - name: delayed
    label: + 2 ms delay
    # 20 control periods = 2 ms at 10 kHz: two cycles of a 1 kHz fieldbus.
    sensors: &delayed {<<: *quantised, delay: 20}
  - name: limited
    label: + 150 N limit, 75 kN/s slew
    sensors: *delayed
    actuators:
      # 150 N: tendon drives sized for what the paper's controllers ask in their own runs (VSC 110 N,
      # FBSA-VSC 108 N on the robot), with a third again in reserve.
      saturation: 150
      # 7.5e4 N/s: the fastest a drive with a 2 ms current loop (80 Hz) slews its whole 150 N
      # (150 N / 2 ms). The robot's inputs act as body wrenches, not as MuJoCo motors, so MuJoCo's
      # filter dynamics (the other ladders' lag) cannot act on them: the slew limit stands in for it.
      rate_limit: 7.5e+4
breaks:
  above:
    # 9e4 N/s summed over the six inputs: each force swinging the whole +-150 N range 25 times a second
    # (6 x 4 x 150 N x 25 Hz), beyond a tendon drive's bandwidth.
    control.total_variation_rate: 9.0e+4
