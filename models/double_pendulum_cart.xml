<!--
  Double inverted pendulum on a cart of paper 003: docs/models/double_pendulum.md §4.

  The dynamic part is exactly the model of docs/models/double_pendulum.md §2: a cart on a slider along +x, two
  hinges about +y (positive angles tilt toward +x), and two point masses on
  massless rods: each pole body's frame sits at its hinge and its <inertial> at
  its tip. MuJoCo needs a positive rotational inertia; 1e-9 keeps the printed
  point-mass equations within 1e-5 of MuJoCo (docs/models/double_pendulum.md §7), and the analytic Lagrangian reads
  it from here, so it matches to rounding. No damping, armature, friction, limits
  or contacts. Every visual geom is massless and non-colliding.

  hinge2 is *relative* (MuJoCo's chain); the paper's x3 is pole 2's absolute angle:
  x3 = qpos[1] + qpos[2] (fuzzy_sm/plants/double_pendulum.py).
-->
<mujoco model="double_pendulum_cart">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.8">
    <flag contact="disable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.1 0.15 0.25" width="512" height="512"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.22 0.25 0.29" rgb2="0.28 0.31 0.35" width="512" height="512" mark="edge" markrgb="0.4 0.43 0.47"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="rail" rgba="0.55 0.57 0.6 1"/>
    <material name="cart" rgba="0.15 0.45 0.8 1"/>
    <material name="pole1" rgba="0.9 0.55 0.1 1"/>
    <material name="pole2" rgba="0.25 0.75 0.35 1"/>
    <material name="mass" rgba="0.85 0.85 0.9 1"/>
    <material name="marker" rgba="0.85 0.2 0.2 1"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0" mass="0"/>
  </default>

  <worldbody>
    <light name="key" pos="0 -3 5" dir="0 0.5 -0.85" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.25" size="12 3 0.05" material="grid"/>
    <geom name="rail" type="box" pos="0 0 -0.07" size="12 0.015 0.015" material="rail"/>
    <!-- Ticks every 0.5 m along the rail (red: the origin). -->
    <geom name="tick_0" type="box" pos="-4 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_1" type="box" pos="-3.5 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_2" type="box" pos="-3 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_3" type="box" pos="-2.5 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_4" type="box" pos="-2 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_5" type="box" pos="-1.5 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_6" type="box" pos="-1 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_7" type="box" pos="-0.5 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_8" type="box" pos="0 -0.03 -0.085" size="0.008 0.008 0.03" material="marker"/>
    <geom name="tick_9" type="box" pos="0.5 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_10" type="box" pos="1 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_11" type="box" pos="1.5 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_12" type="box" pos="2 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_13" type="box" pos="2.5 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_14" type="box" pos="3 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_15" type="box" pos="3.5 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <geom name="tick_16" type="box" pos="4 -0.03 -0.085" size="0.008 0.008 0.03" material="rail"/>
    <camera name="side" pos="0 -4.8 0.95" xyaxes="1 0 0 0 0.03 1" mode="fixed" fovy="45"/>
    <camera name="track" pos="0 -4.8 0.95" xyaxes="1 0 0 0 0.03 1" mode="trackcom" fovy="45"/>

    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0" limited="false" damping="0" armature="0" frictionloss="0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1e-9 1e-9 1e-9"/>
      <geom name="cart" type="box" size="0.2 0.1 0.05" material="cart"/>
      <geom name="wheel_left" type="cylinder" pos="-0.13 0 -0.05" euler="1.5708 0 0" size="0.025 0.105" material="rail"/>
      <geom name="wheel_right" type="cylinder" pos="0.13 0 -0.05" euler="1.5708 0 0" size="0.025 0.105" material="rail"/>
      <body name="pole1" pos="0 0 0">
        <joint name="hinge1" type="hinge" axis="0 1 0" pos="0 0 0" limited="false" damping="0" armature="0" frictionloss="0"/>
        <inertial pos="0 0 1" mass="1" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="pole1_rod" type="capsule" pos="0 0 0.5" size="0.02 0.5" material="pole1"/>
        <geom name="pole1_tip" type="sphere" pos="0 0 1" size="0.06" material="mass"/>
        <body name="pole2" pos="0 0 1">
          <joint name="hinge2" type="hinge" axis="0 1 0" pos="0 0 0" limited="false" damping="0" armature="0" frictionloss="0"/>
          <inertial pos="0 0 1" mass="1" diaginertia="1e-9 1e-9 1e-9"/>
          <geom name="pole2_rod" type="capsule" pos="0 0 0.5" size="0.02 0.5" material="pole2"/>
          <geom name="pole2_tip" type="sphere" pos="0 0 1" size="0.06" material="mass"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="force" joint="slider" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
