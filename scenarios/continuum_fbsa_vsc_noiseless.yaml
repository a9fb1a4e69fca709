# Paper 004 on its own robot, the continuum robot (docs/models/continuum3.md):
# the fuzzy backstepping adaptive VSC per joint, without the noise load
# (compare continuum_vsc_noiseless.yaml).
name: continuum_fbsa_vsc_noiseless
description: >
  FBSA-VSC (Mamdani saturation, adaptive fuzzy estimator, backstepping) of paper 004
  per joint on the continuum robot, stepping from
  q0 = [0.3, 0.3, 0.3, 0, 0, 0] to [0.35, 0.33, 0.32, 0.3, -0.2, 0.25] for 3 s;
  controller model with masses and inertias 20 % light, springs and dampers known; no noise.
seed: 0

plant:
  model: continuum3

controller:
  type: fbsa_vsc
  slope: 10                    # lambda of S = e_dot + lambda e (the backstepping's k1)
  boundary_layer: 0.2          # phi of alpha(S/phi), the seven-rule Mamdani saturation
  K1: 5
  k2: 10                       # second backstepping gain: I = q_ddot_d - lambda e_dot - k2 S - e
  gamma: 5                     # theta' = -gamma S zeta(S), seven triangles of S/phi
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
  role: rival
  interpretations:
    - "the continuum robot: a planar P-R-P-R-P-R chain hanging along gravity whose D and G equal the printed ones except one typo (docs/models/continuum3.md); parameters not printed, chosen"
    - "VSC and FBSA-VSC per joint on the generalized coordinates, actuator forces u = F_coeff(q)^-1 Q; controller model with masses and inertias 20 % light, springs and dampers known"
    - "gains not printed, chosen and untuned: lambda = 10, phi = 0.2, K1 = 5, K2 = 20, K3 = 20, k2 = 10, gamma = 5; the step of every module's length and bending is chosen"
    - "noise: Gaussian, held 10 ms, on every actuator force, std = 0.4 x RMS of u - u(t_f) of the undisturbed VSC (continuum_vsc_noiseless): the holding forces against gravity and the springs are not 'input amplitude'"

expect:                          # our own measured values (seed 0): the regression tests pin them
  - {metric: status, value: ok}
  - {metric: outputs.s1.iae, value: 0.020792599810152954, rel_tolerance: 1.0e-6}
  - {metric: outputs.s1.overshoot, value: 12.213172580189838, rel_tolerance: 1.0e-6}
  - {metric: outputs.s3.iae, value: 0.0037850622110330934, rel_tolerance: 1.0e-6}
  - {metric: outputs.s3.overshoot, value: 3.413810096329903, rel_tolerance: 1.0e-6}
  - {metric: outputs.theta1.iae, value: 0.03643101884141365, rel_tolerance: 1.0e-6}
  - {metric: outputs.theta1.overshoot, value: 0.0, rel_tolerance: 1.0e-6}
  - {metric: control.max_abs, value: 100.62547078168967, rel_tolerance: 1.0e-6}
