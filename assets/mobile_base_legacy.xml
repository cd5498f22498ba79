<!--
  mobile_base_legacy: the holonomic base of mobile_base.xml in the older
  convention of robosuite's legacy bases: slide joint_mobile_forward along +y,
  slide joint_mobile_side along +x, hinge joint_mobile_yaw about +z, in that order in one body, so the
  slides move in the world (initial base) frame and the yaw turns the base on
  top of them. Everything else is as in mobile_base.xml. Each joint is driven by a MuJoCo velocity actuator
  (force = kv * (ctrl - qvel), limited to the force range).

  40 kg, 0.6 m x 0.6 m x 0.25 m chassis (Izz = m (a^2 + b^2) / 12 = 2.4 kg m^2).
  kv = 1500 N s/m on the slides, 1000 N m s/rad on the yaw: explicit-Euler
  stable at 2 ms (kv dt / inertia = 0.075 and 0.83). Force range +-600,
  frictionloss as wheel/bearing losses.
-->
<mujoco model="mobile_base_legacy">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="Euler"/>

  <!-- Looks only (rendering): a floor tiled in 0.5 m squares, so that motion
       shows, and a brighter headlight. -->
  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" width="64" height="64"
             rgb1="0.34 0.35 0.37" rgb2="0.26 0.27 0.29"/>
    <material name="floor" texture="floor" texrepeat="20 20"/>
  </asset>

  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="10 10 0.05" material="floor"/>
    <body name="base" pos="0 0 0.175">
      <joint name="joint_mobile_forward" type="slide" axis="0 1 0" frictionloss="10" damping="1"/>
      <joint name="joint_mobile_side" type="slide" axis="1 0 0" frictionloss="10" damping="1"/>
      <joint name="joint_mobile_yaw" type="hinge" axis="0 0 1" frictionloss="5" damping="1"/>
      <inertial pos="0 0 0" mass="40" diaginertia="1.408 1.408 2.4"/>
      <!-- no contact with the floor: the slides carry the base -->
      <geom name="chassis" type="box" size="0.3 0.3 0.125" contype="0" conaffinity="0" rgba="0.2 0.2 0.25 1"/>
      <geom name="nose" type="box" pos="0.25 0 0.13" size="0.05 0.05 0.01" contype="0" conaffinity="0" rgba="0.9 0.2 0.2 1"/>
      <site name="center" pos="0 0 0" size="0.02"/>
    </body>
  </worldbody>

  <actuator>
    <velocity name="actuator_mobile_forward" joint="joint_mobile_forward" kv="1500" ctrlrange="-1 1" forcerange="-600 600"/>
    <velocity name="actuator_mobile_side" joint="joint_mobile_side" kv="1500" ctrlrange="-1 1" forcerange="-600 600"/>
    <velocity name="actuator_mobile_yaw" joint="joint_mobile_yaw" kv="1000" ctrlrange="-1.5 1.5" forcerange="-600 600"/>
  </actuator>
</mujoco>
