# Robustness ladder of the two-link planar arm (paper 002, and paper 004's secondary check;
# docs/ladder.md): from the scenario as published up to the joint sensors and motors of an arm of
# this size (l1 = 1 m, l2 = 0.7 m) with absolute joint encoders. Joints `j1`, `j2` (rad); inputs
# tau1, tau2 (N m). The arm is controlled at 10 kHz. Levels are cumulative.
name: two_link_arm
description: >
  Bench realism for the two-link arm: ideal, then joint-sensor noise, then 16-bit encoder
  quantisation with a filtered-derivative velocity, then a 2 ms measurement delay, then a
  1000 N m torque limit with a 2 ms torque lag.
model: two_link_arm
metric: {path: outputs.x1.iae, label: "joint 1 angle x1: IAE [rad s]"}
levels:
  - name: ideal
    label: ideal
  - name: noise
    label: noise
    sensors:
      # 1e-4 rad: about one least significant bit of a 16-bit absolute joint encoder (2 pi / 65536 =
      # 9.6e-5 rad), the noise of its reading.
      position: {all: {noise: 1.0e-4}}
      velocity:
        source: measured
        # 0.005 rad/s: a joint tachometer's ripple, about 1 % of the joints' typical 0.5 rad/s here.
        noise: {all: 0.005}
  - name: quantised
    label: noise + quantisation
    sensors: &quantised
      position: {all: {noise: 1.0e-4, counts_per_revolution: 65536}}   # 16-bit absolute joint encoders
      velocity:
        # differentiated encoder positions through a 50 Hz first-order filter: it passes the arm's
        # responses (settling in 0.1-3 s) and cuts the differentiated steps (0.96 rad/s per count at 10 kHz)
        source: filtered
        cutoff: 50
  - name: delayed
    label: + 2 ms delay
    # 20 control periods = 2 ms at 10 kHz: two cycles of a 1 kHz fieldbus between the drives and the controller.
    sensors: &delayed {<<: *quantised, delay: 20}
  - name: limited
    label: + 1000 N m limit, 2 ms lag
    sensors: *delayed
    actuators:
      # 1000 N m: motors sized for what the papers' controllers ask in their own runs (AFSMC 392 N m,
      # SMC 932, VSC 244, FBSA-VSC 925); only the computed-torque PD's start (5085 N m) goes beyond it.
      saturation: 1000
      lag: 0.002                      # a current loop closing at 80 Hz (tau = 1 / (2 pi 80 Hz))
breaks:
  above:
    # 2e5 N m/s summed over the two joints: each torque swinging the whole +-1000 N m range 25 times a
    # second (2 x 4 x 1000 N m x 25 Hz), beyond a geared joint's mechanical bandwidth.
    control.total_variation_rate: 2.0e+5
