# Paper 004 on the two-link arm (docs/models/two_link_arm.md §9.2; controller:
# docs/controllers/vsc.md): the fuzzy
# backstepping adaptive VSC stepping to [pi/4, pi/4] under the same band-limited
# white-noise torque load as scenarios/arm_vsc.yaml (the paper: 0 % overshoot vs 16 %).
# The labels A15, ... name readings of the paper: docs/controllers/vsc.md "Interpretations".
name: arm_fbsa_vsc
description: >
  FBSA-VSC of paper 004 (Mamdani saturation, adaptive fuzzy estimator, backstepping) stepping the arm from rest at [0, 0] to [pi/4, pi/4]
  under a band-limited white-noise torque load of 40 % of the input amplitude;
  nominal model with masses 20 % low, friction unknown to the controller.
seed: 0

plant:
  model: two_link_arm          # true masses m1 = 3, m2 = 2.5; paper 002's friction included (docs/models/two_link_arm.md §9.2)

controller:
  type: fbsa_vsc
  slope: 10                    # lambda of S = e_dot + lambda e (the backstepping's k1)
  boundary_layer: 0.2          # phi of alpha(S/phi), the seven-rule Mamdani saturation
  K1: 30
  k2: 10                       # second backstepping gain: I = q_ddot_d - lambda e_dot - k2 S - e
  gamma: 20                    # theta' = -gamma S zeta(S), seven triangles of S/phi
  nominal: {link1_mass: 2.4, link2_mass: 2.0}   # D_hat, h_hat with masses 20 % low

initial_state: [0, 0, 0, 0]

reference:
  x1: {type: constant, value: "pi/4"}
  x2: {type: constant, value: "pi/4"}

disturbances:
  - type: joint_torque         # band-limited white noise torque load, 40 % of the input amplitude (A23):
    name: noise                # Gaussian, held 10 ms, std = 0.4 x RMS of the undisturbed VSC's torque
    torque:
      j1: {type: white_noise, sample_time: 0.01, rms_of: {scenario: arm_vsc_noiseless.yaml, signal: tau1, fraction: 0.4}}
      j2: {type: white_noise, sample_time: 0.01, rms_of: {scenario: arm_vsc_noiseless.yaml, signal: tau2, fraction: 0.4}}

simulation:
  duration: 3
  timestep: 0.0001
  integrator: RK4

metrics:
  settling_band: 0.01
  late_window: 1               # max |e| over the last second

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 360, camera: side}

paper:
  id: "004"
  title: "Artificial Error Tuning Based on Design a Novel SISO Fuzzy Backstepping Adaptive Variable Structure Control"
  citation: "authors and venue unknown to us: cited by its title"
  system: two-link arm           # the claim checked on a second robot, paper 002's arm
  secondary: true
  role: proposed
  claims:
    - {metric: "outputs.x1.overshoot", value: 0, abs_tolerance: 1, unit: "%", label: "overshoot", source: "text, simulation results"}
  interpretations:
    - "the secondary check: the claim on the two-link arm of paper 002 with constant masses (scenarios/continuum_*.yaml run the paper's own continuum robot)"
    - "VSC and FBSA-VSC structure reconstructed from garbled equations; gains not printed, K3 = 35 chosen to give the paper's order of VSC overshoot (A19-A24)"
    - "noise: Gaussian, held 10 ms, std = 0.4 x RMS of the undisturbed VSC's torque, measured on arm_vsc_noiseless (A23)"
    - "controller model with masses 20 % low, friction unknown to it (docs/models/two_link_arm.md §9.2)"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.x1.iae, value: 0.17227179415266247, rel_tolerance: 1.0e-6}
  - {metric: outputs.x1.rmse, value: 0.17118807440395367, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.iae, value: 0.11467085766696511, rel_tolerance: 1.0e-6}
  - {metric: outputs.x2.rmse, value: 0.13535069697781668, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 924.5142651534204, rel_tolerance: 1.0e-6}
