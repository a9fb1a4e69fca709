<!--
  Cart-pole of papers 001 (HFSMC) and 000 (AFHTSMC): docs/models/cartpole.md §4.

  The dynamic part is exactly the model of docs/models/cartpole.md §2: a slider along +x carrying the
  cart, a hinge about -y carrying a uniform pole of half-length l (centre of
  mass at z = l, inertia m_p l^2 / 3 about it), no damping, armature, friction,
  limits or contacts. Every visual geom is massless and non-colliding, so the
  rail, floor and wheels below change nothing in the dynamics.

  The analytic plant (fuzzy_sm/plants/cartpole.py) reads m_c, m_p, l, the pole
  inertia and g from this file once compiled: edit the numbers here, not there.
  Hinge axis 0 -1 0: positive theta leans the pole toward -x (the papers' sign
  convention, docs/models/cartpole.md §1); with 0 1 0 the signs of b1 and f2 flip.
-->
<mujoco model="cartpole">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.8">
    <flag contact="disable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.1 0.15 0.25" width="512" height="512"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.22 0.25 0.29" rgb2="0.28 0.31 0.35" width="512" height="512" mark="edge" markrgb="0.4 0.43 0.47"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="rail" rgba="0.55 0.57 0.6 1"/>
    <material name="cart" rgba="0.15 0.45 0.8 1"/>
    <material name="pole" rgba="0.9 0.55 0.1 1"/>
    <material name="marker" rgba="0.85 0.2 0.2 1"/>
  </asset>

  <default>
    <!-- Visual-only geoms: no mass, no collision. -->
    <geom contype="0" conaffinity="0" mass="0"/>
  </default>

  <worldbody>
    <light name="key" pos="0 -3 4" dir="0 0.6 -0.8" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.25" size="12 3 0.05" material="grid"/>
    <geom name="rail" type="box" pos="0 0 -0.07" size="12 0.015 0.015" material="rail"/>
    <!-- Ticks every 0.5 m along the rail (red: the origin), so cart motion reads in the video. -->
    <geom name="tick_0" type="box" pos="-3 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_1" type="box" pos="-2.5 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_2" type="box" pos="-2 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_3" type="box" pos="-1.5 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_4" type="box" pos="-1 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_5" type="box" pos="-0.5 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_6" type="box" pos="0 -0.02 -0.085" size="0.006 0.006 0.03" material="marker"/>
    <geom name="tick_7" type="box" pos="0.5 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_8" type="box" pos="1 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_9" type="box" pos="1.5 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_10" type="box" pos="2 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_11" type="box" pos="2.5 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <geom name="tick_12" type="box" pos="3 -0.02 -0.085" size="0.006 0.006 0.03" material="rail"/>
    <camera name="side" pos="0 -2.7 0.5" xyaxes="1 0 0 0 0.04 1" mode="fixed" fovy="45"/>
    <camera name="track" pos="0 -2.7 0.5" xyaxes="1 0 0 0 0.04 1" mode="trackcom" fovy="45"/>

    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0" limited="false" damping="0" armature="0" frictionloss="0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1e-3 1e-3 1e-3"/>
      <geom name="cart" type="box" size="0.1 0.05 0.05" material="cart"/>
      <geom name="wheel_left" type="cylinder" pos="-0.065 0 -0.05" euler="1.5708 0 0" size="0.02 0.055" material="rail"/>
      <geom name="wheel_right" type="cylinder" pos="0.065 0 -0.05" euler="1.5708 0 0" size="0.02 0.055" material="rail"/>
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 -1 0" pos="0 0 0" limited="false" damping="0" armature="0" frictionloss="0"/>
        <!-- m_p = 0.05, l = 0.5: diaginertia = m_p l^2 / 3 = 0.0041666... about x and y. -->
        <inertial pos="0 0 0.5" mass="0.05" diaginertia="0.004166666666666667 0.004166666666666667 1e-9"/>
        <geom name="pole" type="capsule" fromto="0 0 0 0 0 1" size="0.012" material="pole"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="force" joint="slider" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
