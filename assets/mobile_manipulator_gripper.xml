<!--
  mobile_manipulator_gripper: the arm of arm7_robot.xml on the holonomic base
  of mobile_base.xml, with a parallel two-finger hand at its flange, named as
  robosuite names a Panda on a mobile base, so robosuite's default configs
  resolve on it:
    arm       base body robot0_base, joints robot0_joint1..7, torque motors
              robot0_torq_j1..7, frame site robot0_right_center, hand body
              robot0_right_hand
    gripper   prefix gripper0_right_: slide joints finger_joint1/2, position
              actuators gripper_finger_joint1/2, sites grip_site and
              grip_site_cylinder on the eef body
    base      prefix mobilebase0_: slide joints joint_mobile_forward/side,
              hinge joint_mobile_yaw, velocity actuators
              actuator_mobile_forward/side/yaw, frame site center

  Arm and base: kinematics, inertias, limits and actuators of arm7_robot.xml
  and mobile_base.xml (see the comments there for their sources), written out
  here with the prefixed names.

  Hand, from Franka's published numbers for the Franka Hand: mass 0.73 kg;
  mounted on the flange turned -45 deg about the flange's z axis; fingers
  slide along the hand's y axis 0.0584 m from the flange; the tool centre
  point (grip_site) 0.1034 m from the flange; a stroke of 0.04 m per finger
  (80 mm opening); 70 N continuous grasping force (the actuators'
  forcerange). Finger joint 1 moves its finger towards +y (0 closed, 0.04
  open), finger joint 2 the other towards -y (0 closed, -0.04 open), and
  each position actuator's ctrlrange is its joint's range, so that with
  robosuite's PandaGripper formatting an action of -1 opens the hand and +1
  closes it. Boxes (with the inertias of uniform boxes) approximate the
  hand (about 200 x 60 x 40 mm) and the fingers (45 mm long); the finger
  pads collide (with each other, the floor and objects), the hand does
  not. The pads' inner faces are 1 mm from the centre plane when closed.
  Not published, chosen here: finger mass 15 g; finger armature 0.1 kg (the
  reflected inertia of the drive) and damping 40 N s/m; position gain
  kp = 800 N/m (32 N at the full 0.04 m error), so each finger follows its
  set point with a time constant of about damping / kp = 0.05 s and the
  2 ms Euler step is stable (kp dt^2 / m = 0.03).
-->
<mujoco model="mobile_manipulator_gripper">
  <compiler angle="radian"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="Euler"/>

  <!-- Looks only (rendering): a floor tiled in 0.5 m squares and a brighter
       headlight. -->
  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" width="64" height="64"
             rgb1="0.34 0.35 0.37" rgb2="0.26 0.27 0.29"/>
    <material name="floor" texture="floor" texrepeat="20 20"/>
  </asset>

  <default>
    <default class="robot0_arm">
      <joint type="hinge" axis="0 0 1" damping="0.1" armature="0.5" limited="true"/>
      <geom type="capsule" contype="0" conaffinity="0" rgba="0.92 0.92 0.95 1"/>
      <default class="robot0_wrist">
        <joint armature="0.1"/>
      </default>
    </default>
    <default class="gripper0_right_finger">
      <joint type="slide" axis="0 1 0" limited="true" damping="40" armature="0.1"/>
      <geom type="box" size="0.01 0.006 0.0225" pos="0 0 0.0225" contype="1" conaffinity="1"
            condim="4" friction="1 0.005 0.0001" rgba="0.5 0.5 0.5 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="10 10 0.05" material="floor"/>
    <body name="mobilebase0_base" pos="0 0 0.175">
      <joint name="mobilebase0_joint_mobile_forward" type="slide" axis="1 0 0" frictionloss="10" damping="1"/>
      <joint name="mobilebase0_joint_mobile_side" type="slide" axis="0 1 0" frictionloss="10" damping="1"/>
      <joint name="mobilebase0_joint_mobile_yaw" type="hinge" axis="0 0 1" frictionloss="5" damping="1"/>
      <inertial pos="0 0 0" mass="40" diaginertia="1.408 1.408 2.4"/>
      <geom name="mobilebase0_chassis" type="box" size="0.3 0.3 0.125" contype="0" conaffinity="0" rgba="0.2 0.2 0.25 1"/>
      <site name="mobilebase0_center" pos="0 0 0" size="0.02"/>
      <body name="robot0_base" pos="0.15 0 0.125">
        <body name="robot0_link0" childclass="robot0_arm">
          <site name="robot0_right_center" pos="0 0 0" size="0.01"/>
          <geom name="robot0_link0_geom" fromto="0 0 0.03 0 0 0.2" size="0.07"/>
          <body name="robot0_link1" pos="0 0 0.333">
            <inertial pos="3.875e-3 2.081e-3 -4.762e-2" mass="4.970684"
                      fullinertia="0.70337 0.70661 0.009117 -1.39e-4 6.772e-3 1.9169e-2"/>
            <joint name="robot0_joint1" range="-2.8973 2.8973"/>
            <geom name="robot0_link1_geom" fromto="0 0 -0.13 0 0 0" size="0.06"/>
            <body name="robot0_link2" quat="0.70710678 -0.70710678 0 0">
              <inertial pos="-3.141e-3 -2.872e-2 3.495e-3" mass="0.646926"
                        fullinertia="7.962e-3 2.811e-2 2.5995e-2 -3.925e-3 1.0254e-2 7.04e-4"/>
              <joint name="robot0_joint2" range="-1.7628 1.7628"/>
              <geom name="robot0_link2_geom" fromto="0 0 0 0 -0.2 0" size="0.06"/>
              <body name="robot0_link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0">
                <inertial pos="2.7518e-2 3.9252e-2 -6.6502e-2" mass="3.228604"
                          fullinertia="3.7242e-2 3.6155e-2 1.083e-2 -4.761e-3 -1.1396e-2 -1.2805e-2"/>
                <joint name="robot0_joint3" range="-2.8973 2.8973"/>
                <geom name="robot0_link3_geom" fromto="0 0 -0.12 0.0825 0 0" size="0.055"/>
                <body name="robot0_link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0">
                  <inertial pos="-5.317e-2 1.04419e-1 2.7454e-2" mass="3.587895"
                            fullinertia="2.5853e-2 1.9552e-2 2.8323e-2 7.796e-3 -1.332e-3 8.641e-3"/>
                  <joint name="robot0_joint4" range="-3.0718 -0.0698"/>
                  <geom name="robot0_link4_geom" fromto="0 0 0 -0.0825 0.25 0" size="0.055"/>
                  <body name="robot0_link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0">
                    <inertial pos="-1.1953e-2 4.1065e-2 -3.8437e-2" mass="1.225946"
                              fullinertia="3.5549e-2 2.9474e-2 8.627e-3 -2.117e-3 -4.037e-3 2.29e-4"/>
                    <joint name="robot0_joint5" class="robot0_wrist" range="-2.8973 2.8973"/>
                    <geom name="robot0_link5_geom" fromto="0 0 -0.25 0 0 0" size="0.05"/>
                    <body name="robot0_link6" quat="0.70710678 0.70710678 0 0">
                      <inertial pos="6.0149e-2 -1.4117e-2 -1.0517e-2" mass="1.666555"
                                fullinertia="1.964e-3 4.354e-3 5.433e-3 1.09e-4 -1.158e-3 3.41e-4"/>
                      <joint name="robot0_joint6" class="robot0_wrist" range="-0.0175 3.7525"/>
                      <geom name="robot0_link6_geom" fromto="0 0 0 0.088 0 0" size="0.045"/>
                      <body name="robot0_link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0">
                        <inertial pos="1.0517e-2 -4.252e-3 6.1597e-2" mass="0.735522"
                                  fullinertia="1.2516e-2 1.0027e-2 4.815e-3 -4.28e-4 -1.196e-3 -7.41e-4"/>
                        <joint name="robot0_joint7" class="robot0_wrist" range="-2.8973 2.8973"/>
                        <geom name="robot0_link7_geom" type="cylinder" fromto="0 0 0 0 0 0.107" size="0.04"/>
                        <site name="robot0_flange" pos="0 0 0.107" size="0.01"/>
                        <!-- the hand: -45 deg about the flange's z axis -->
                        <body name="robot0_right_hand" pos="0 0 0.107" quat="0.92387953 0 0 -0.38268343">
                          <body name="gripper0_right_right_gripper">
                            <inertial pos="0 0 0.03" mass="0.73" diaginertia="0.00265 0.00032 0.00253"/>
                            <geom name="gripper0_right_hand_geom" type="box" pos="0 0 0.03" size="0.02 0.1 0.03"
                                  contype="0" conaffinity="0" rgba="0.95 0.95 0.95 1"/>
                            <body name="gripper0_right_eef" pos="0 0 0.1034">
                              <site name="gripper0_right_grip_site" pos="0 0 0" size="0.005" rgba="1 0 0 0.5"/>
                              <site name="gripper0_right_grip_site_cylinder" type="cylinder" pos="0 0 0"
                                    size="0.002 0.2" rgba="0 1 0 0.3"/>
                            </body>
                            <body name="gripper0_right_leftfinger" pos="0 0.0065 0.0584">
                              <inertial pos="0 0 0.0225" mass="0.015" diaginertia="2.7e-6 3.0e-6 6.8e-7"/>
                              <joint name="gripper0_right_finger_joint1" class="gripper0_right_finger" range="0 0.04"/>
                              <geom name="gripper0_right_finger1_pad" class="gripper0_right_finger"/>
                            </body>
                            <body name="gripper0_right_rightfinger" pos="0 -0.0065 0.0584">
                              <inertial pos="0 0 0.0225" mass="0.015" diaginertia="2.7e-6 3.0e-6 6.8e-7"/>
                              <joint name="gripper0_right_finger_joint2" class="gripper0_right_finger" range="-0.04 0"/>
                              <geom name="gripper0_right_finger2_pad" class="gripper0_right_finger"/>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="mobilebase0_actuator_mobile_forward" joint="mobilebase0_joint_mobile_forward" kv="1500"
              ctrllimited="true" ctrlrange="-1 1" forcelimited="true" forcerange="-600 600"/>
    <velocity name="mobilebase0_actuator_mobile_side" joint="mobilebase0_joint_mobile_side" kv="1500"
              ctrllimited="true" ctrlrange="-1 1" forcelimited="true" forcerange="-600 600"/>
    <velocity name="mobilebase0_actuator_mobile_yaw" joint="mobilebase0_joint_mobile_yaw" kv="1000"
              ctrllimited="true" ctrlrange="-1.5 1.5" forcelimited="true" forcerange="-600 600"/>
    <motor name="robot0_torq_j1" joint="robot0_joint1" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_torq_j2" joint="robot0_joint2" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_torq_j3" joint="robot0_joint3" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_torq_j4" joint="robot0_joint4" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_torq_j5" joint="robot0_joint5" ctrllimited="true" ctrlrange="-12 12"/>
    <motor name="robot0_torq_j6" joint="robot0_joint6" ctrllimited="true" ctrlrange="-12 12"/>
    <motor name="robot0_torq_j7" joint="robot0_joint7" ctrllimited="true" ctrlrange="-12 12"/>
    <position name="gripper0_right_gripper_finger_joint1" joint="gripper0_right_finger_joint1" kp="800"
              ctrllimited="true" ctrlrange="0 0.04" forcelimited="true" forcerange="-70 70"/>
    <position name="gripper0_right_gripper_finger_joint2" joint="gripper0_right_finger_joint2" kp="800"
              ctrllimited="true" ctrlrange="-0.04 0" forcelimited="true" forcerange="-70 70"/>
  </actuator>

  <keyframe>
    <!-- base at the origin, arm in its "ready" pose, fingers open -->
    <key name="home" qpos="0 0 0 0 -0.785398 0 -2.356194 0 1.570796 0.785398 0.04 -0.04"/>
  </keyframe>
</mujoco>
