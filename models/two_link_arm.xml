<!--
  Two-link planar arm of paper 002: docs/models/two_link_arm.md §4.

  The arm moves in the world x-z plane under gravity -z. Both hinges turn about
  0 -1 0, so a positive angle turns +x toward +z (counter-clockwise, lifting);
  x1 is measured from the horizontal, x2 relative to link 1. Each link is
  massless with a point mass at its far end: link1's <inertial> at (l1, 0, 0),
  link2 (starting at link 1's mass) with its <inertial> at (l2, 0, 0). MuJoCo needs
  positive inertias: 1e-12 changes M by about 2e-12. No damping, armature, limits
  or contacts; paper 002's friction F_d(x) x' + F_s sgn(x') is not expressible in
  MJCF, so its coefficients are stored below as <numeric> data and the plant
  applies it through qfrc_applied (fuzzy_sm/plants/two_link_arm.py).
  Every visual geom is massless and non-colliding.
-->
<mujoco model="two_link_arm">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0001" integrator="RK4" gravity="0 0 -9.8">
    <flag contact="disable"/>
  </option>

  <custom>
    <!-- paper 002 §4: F_d(x) = diag(5 cos x1, 3 cos x2) [N m s/rad], F_s = (1.8, 1.2) sgn(x') [N m] -->
    <numeric name="viscous_friction" data="5 3"/>
    <numeric name="coulomb_friction" data="1.8 1.2"/>
  </custom>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.1 0.15 0.25" width="512" height="512"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.22 0.25 0.29" rgb2="0.28 0.31 0.35" width="512" height="512" mark="edge" markrgb="0.4 0.43 0.47"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="base" rgba="0.45 0.47 0.5 1"/>
    <material name="link1" rgba="0.15 0.45 0.8 1"/>
    <material name="link2" rgba="0.9 0.55 0.1 1"/>
    <material name="mass" rgba="0.85 0.85 0.9 1"/>
    <material name="horizon" rgba="0.85 0.2 0.2 0.6"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0" mass="0"/>
  </default>

  <worldbody>
    <light name="key" pos="0 -3 4" dir="0 0.6 -0.8" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0.5 -1.9" size="6 4 0.05" material="grid"/>
    <geom name="pedestal" type="cylinder" pos="0 0.12 -0.95" size="0.06 0.95" material="base"/>
    <geom name="shoulder" type="cylinder" pos="0 0.06 0" euler="1.5708 0 0" size="0.07 0.06" material="base"/>
    <!-- x1 = 0: the horizontal through the shoulder -->
    <geom name="horizon" type="box" pos="0.9 0.1 0" size="0.9 0.003 0.003" material="horizon"/>
    <camera name="side" pos="0 -5.4 0" xyaxes="1 0 0 0 0 1" mode="fixed" fovy="45"/>

    <body name="link1" pos="0 0 0">
      <joint name="j1" type="hinge" axis="0 -1 0" pos="0 0 0" limited="false" damping="0" armature="0" frictionloss="0"/>
      <inertial pos="1.0 0 0" mass="3" diaginertia="1e-12 1e-12 1e-12"/>
      <geom name="link1_rod" type="capsule" pos="0.5 0 0" euler="0 1.5708 0" size="0.03 0.5" material="link1"/>
      <geom name="link1_mass" type="sphere" pos="1.0 0 0" size="0.07" material="mass"/>
      <body name="link2" pos="1.0 0 0">
        <joint name="j2" type="hinge" axis="0 -1 0" pos="0 0 0" limited="false" damping="0" armature="0" frictionloss="0"/>
        <inertial pos="0.7 0 0" mass="2.5" diaginertia="1e-12 1e-12 1e-12"/>
        <geom name="link2_rod" type="capsule" pos="0.35 0 0" euler="0 1.5708 0" size="0.025 0.35" material="link2"/>
        <geom name="link2_mass" type="sphere" pos="0.7 0 0" size="0.06" material="mass"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="tau1" joint="j1" gear="1" ctrllimited="false"/>
    <motor name="tau2" joint="j2" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
