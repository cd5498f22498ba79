<!--
  arm7_tabletop: the arm of arm7_robot.xml beside a table with four 6 cm
  blocks resting on it: a scene whose physics has contacts to resolve on
  every step, as robosuite's tabletop tasks do (the arm itself does not
  collide, as in arm7.xml). For benchmarks and examples/rl_loop.rs: the arm's
  joints, motors and keyframe "home" are those of arm7.xml; the keyframe
  also places the blocks.
-->
<mujoco model="arm7_tabletop">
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

  <default>
    <default class="block">
      <geom type="box" size="0.03 0.03 0.03" mass="0.2" contype="1" conaffinity="1"
            rgba="0.8 0.3 0.2 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.05" material="floor"/>
    <!-- Top at z = 0.3, in front of the arm. -->
    <geom name="table" type="box" pos="0.65 0 0.15" size="0.25 0.4 0.15" contype="1"
          conaffinity="1" rgba="0.6 0.5 0.4 1"/>
    <body name="block1"><freejoint/><geom class="block"/></body>
    <body name="block2"><freejoint/><geom class="block"/></body>
    <body name="block3"><freejoint/><geom class="block"/></body>
    <body name="block4"><freejoint/><geom class="block"/></body>
  </worldbody>

  <!-- Readings only (no effect on the physics): block 1's linear velocity,
       for examples/rl_loop.rs. -->
  <sensor>
    <framelinvel name="block1_linvel" objtype="body" objname="block1"/>
  </sensor>

  <keyframe>
    <!-- arm7's "home", then the blocks at x = 0.6, y = -0.225 .. 0.225. -->
    <key name="home" qpos="0 -0.785398 0 -2.356194 0 1.570796 0.785398
                           0.6 -0.225 0.33 1 0 0 0   0.6 -0.075 0.33 1 0 0 0
                           0.6  0.075 0.33 1 0 0 0   0.6  0.225 0.33 1 0 0 0"/>
  </keyframe>
</mujoco>
