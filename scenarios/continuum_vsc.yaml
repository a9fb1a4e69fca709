# Paper 004 on its own robot, the continuum robot (docs/models/continuum3.md):
# the classical VSC per joint under band-limited white noise on every actuator
# force (compare continuum_fbsa_vsc.yaml; the paper: 16 % overshoot vs 0 %).
name: continuum_vsc
description: >
  Classical VSC of paper 004 per joint on the continuum robot, stepping from
  q0 = [0.3, 0.3, 0.3, 0, 0, 0] to [0.35, 0.33, 0.32, 0.3, -0.2, 0.25] for 3 s;
  controller model with masses and inertias 20 % light, springs and dampers known; white noise on every actuator force of 40 % of
  the input amplitude.
seed: 0

plant:
  model: continuum3

controller:
  type: vsc
  slope: 10                    # lambda of S = e_dot + lambda e
  boundary_layer: 0.2          # phi
  K1: 5
  K2: 20
  K3: 20
  nominal: {mass1: 0.48, mass2: 0.32, mass3: 0.16,          # 0.8 x (0.6, 0.4, 0.2) kg
            inertia1: 0.016, inertia2: 0.012, inertia3: 0.008}  # 0.8 x (0.02, 0.015, 0.01) kg m^2

initial_state: [0.3, 0.3, 0.3, 0, 0, 0, 0, 0, 0, 0, 0, 0]

reference:
  s1: {type: constant, value: 0.35}
  s2: {type: constant, value: 0.33}
  s3: {type: constant, value: 0.32}
  theta1: {type: constant, value: 0.3}
  theta2: {type: constant, value: -0.2}
  theta3: {type: constant, value: 0.25}

disturbances:
  - type: input_load           # band-limited white noise on the actuator forces, 40 % of the input amplitude:
    name: noise                # Gaussian, held 10 ms, std = 0.4 x RMS of u - u(t_f) of the undisturbed VSC
    input:
      u1: {type: white_noise, sample_time: 0.01, rms_of: {scenario: continuum_vsc_noiseless.yaml, signal: u1, fraction: 0.4, about: final}}
      u2: {type: white_noise, sample_time: 0.01, rms_of: {scenario: continuum_vsc_noiseless.yaml, signal: u2, fraction: 0.4, about: final}}
      u3: {type: white_noise, sample_time: 0.01, rms_of: {scenario: continuum_vsc_noiseless.yaml, signal: u3, fraction: 0.4, about: final}}
      u4: {type: white_noise, sample_time: 0.01, rms_of: {scenario: continuum_vsc_noiseless.yaml, signal: u4, fraction: 0.4, about: final}}
      u5: {type: white_noise, sample_time: 0.01, rms_of: {scenario: continuum_vsc_noiseless.yaml, signal: u5, fraction: 0.4, about: final}}
      u6: {type: white_noise, sample_time: 0.01, rms_of: {scenario: continuum_vsc_noiseless.yaml, signal: u6, fraction: 0.4, about: final}}

simulation:
  duration: 3
  timestep: 0.0001
  integrator: RK4

metrics:
  settling_band: 0.01
  late_window: 1               # max |e| over the last second

outputs:
  video: {enabled: true, fps: 30, width: 640, height: 480, camera: side}

paper:
  id: "004"
  title: "Artificial Error Tuning Based on Design a Novel SISO Fuzzy Backstepping Adaptive Variable Structure Control"
  citation: "authors and venue unknown to us: cited by its title"
  system: continuum robot        # the paper's own robot: the primary check
  role: comparison
  claims:
    - {metric: "outputs.s1.overshoot", value: 16, unit: "%", label: "overshoot of s1", source: "text, simulation results"}
    - {metric: "outputs.s2.overshoot", value: 16, unit: "%", label: "overshoot of s2", source: "text, simulation results"}
    - {metric: "outputs.s3.overshoot", value: 16, unit: "%", label: "overshoot of s3", source: "text, simulation results"}
  interpretations:
    - "the continuum robot: a planar P-R-P-R-P-R chain hanging along gravity whose D and G equal the printed ones except one typo (docs/models/continuum3.md); parameters not printed, chosen"
    - "VSC and FBSA-VSC per joint on the generalized coordinates, actuator forces u = F_coeff(q)^-1 Q; controller model with masses and inertias 20 % light, springs and dampers known"
    - "gains not printed, chosen and untuned: lambda = 10, phi = 0.2, K1 = 5, K2 = 20, K3 = 20, k2 = 10, gamma = 5; the step of every module's length and bending is chosen"
    - "noise: Gaussian, held 10 ms, on every actuator force, std = 0.4 x RMS of u - u(t_f) of the undisturbed VSC (continuum_vsc_noiseless): the holding forces against gravity and the springs are not 'input amplitude'"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.s1.iae, value: 0.013172943423261592, rel_tolerance: 1.0e-6}
  - {metric: outputs.s1.overshoot, value: 16.325864298728625, rel_tolerance: 1.0e-6}
  - {metric: outputs.s3.iae, value: 0.003713236093998835, rel_tolerance: 1.0e-6}
  - {metric: outputs.s3.overshoot, value: 10.16438082828557, rel_tolerance: 1.0e-6}
  - {metric: outputs.theta1.iae, value: 0.034408872496227705, rel_tolerance: 1.0e-6}
  - {metric: outputs.theta1.overshoot, value: 1.3347985573524679, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 110.35440000000006, rel_tolerance: 1.0e-6}
