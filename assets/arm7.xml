<!--
  arm7: the arm of arm7_robot.xml (whose comment gives its sources) on a
  floor, with Franka's "ready" pose as keyframe "home".
-->
<mujoco model="arm7">
  <include file="arm7_robot.xml"/>

  <!-- Looks only (rendering): a floor tiled in 0.5 m squares, so that motion
       shows, and a brighter headlight. -->
  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" width="64" height="64"
             rgb1="0.34 0.35 0.37" rgb2="0.26 0.27 0.29"/>
    <material name="floor" texture="floor" texrepeat="4 4"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.05" material="floor"/>
  </worldbody>

  <keyframe>
    <!-- Franka's "ready" pose -->
    <key name="home" qpos="0 -0.785398 0 -2.356194 0 1.570796 0.785398"/>
  </keyframe>
</mujoco>
