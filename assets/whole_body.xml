<!--
  whole_body: two arms with grippers on a two-joint torso on a holonomic
  base, named as robosuite names a whole-body robot (GR1's torso and arm
  joint names, a mobile base, Panda grippers), so that robosuite's
  whole-body configs (default_gr1.json, default_tiago_whole_body_ik.json,
  default_pandaomron_whole_body_ik.json) resolve on it:
    base      prefix mobilebase0_: slide joints joint_mobile_forward/side,
              hinge joint_mobile_yaw, velocity actuators
              actuator_mobile_forward/side/yaw, frame site center
    robot     body robot0_base on the base (turned 0.3 rad about z);
              torso joints robot0_torso_waist_yaw/pitch, torque motors of
              the same names; arms robot0_r_* and robot0_l_* (GR1's
              shoulder_pitch .. wrist_pitch), torque motors of the same
              names, right first; frame sites robot0_right_center and
              robot0_left_center on each arm's first link
    grippers  prefixes gripper0_right_ and gripper0_left_: the Panda hand
              of mobile_manipulator_gripper.xml (finger_joint1/2, position
              actuators gripper_finger_joint1/2, sites grip_site and
              grip_site_cylinder)

  Arms: the kinematics, masses, limits and actuator ranges of arm7_robot.xml
  (a Panda; see the comments there), with each link's inertia given by the
  diagonal of its published inertia tensor (diaginertia), so that no MuJoCo
  build diagonalises a full tensor differently. Torso: 8 kg, a box of
  0.2 x 0.4 x 0.3 m; motors of 150 Nm. Nothing collides (contype 0), so
  the golden runs have no contact solver in them; the base's joints have
  damping only (no friction loss), for the same reason.
-->
<mujoco model="whole_body">
  <compiler angle="radian"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="Euler"/>

  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" width="64" height="64"
             rgb1="0.34 0.35 0.37" rgb2="0.26 0.27 0.29"/>
    <material name="floor" texture="floor" texrepeat="20 20"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0"/>
    <default class="robot0_arm">
      <joint type="hinge" axis="0 0 1" damping="0.1" armature="0.5" limited="true"/>
      <geom type="capsule" rgba="0.92 0.92 0.95 1"/>
      <default class="robot0_wrist">
        <joint armature="0.1"/>
      </default>
    </default>
    <default class="finger">
      <joint type="slide" axis="0 1 0" limited="true" damping="40" armature="0.1"/>
      <geom type="box" size="0.01 0.006 0.0225" pos="0 0 0.0225" rgba="0.5 0.5 0.5 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="10 10 0.05" material="floor"/>
    <body name="mobilebase0_base" pos="0 0 0.175">
      <joint name="mobilebase0_joint_mobile_forward" type="slide" axis="1 0 0" damping="20"/>
      <joint name="mobilebase0_joint_mobile_side" type="slide" axis="0 1 0" damping="20"/>
      <joint name="mobilebase0_joint_mobile_yaw" type="hinge" axis="0 0 1" damping="10"/>
      <inertial pos="0 0 0" mass="40" diaginertia="1.408 1.408 2.4"/>
      <geom name="mobilebase0_chassis" type="box" size="0.3 0.3 0.125" rgba="0.2 0.2 0.25 1"/>
      <site name="mobilebase0_center" pos="0 0 0" size="0.02"/>
      <body name="robot0_base" pos="0.05 0 0.125" quat="0.98877108 0 0 0.14943813">
        <geom name="robot0_base_geom" type="cylinder" fromto="0 0 0 0 0 0.3" size="0.08" rgba="0.3 0.3 0.35 1"/>
        <body name="robot0_torso" pos="0 0 0.35">
          <inertial pos="0 0 0.15" mass="8" diaginertia="0.2 0.18 0.08"/>
          <joint name="robot0_torso_waist_yaw" type="hinge" axis="0 0 1" limited="true" range="-1.2 1.2" damping="2" armature="0.5"/>
          <joint name="robot0_torso_waist_pitch" type="hinge" axis="0 1 0" limited="true" range="-0.4 0.9" damping="2" armature="0.5"/>
          <geom name="robot0_torso_geom" type="box" pos="0 0 0.15" size="0.1 0.2 0.15" rgba="0.9 0.9 0.92 1"/>
          <site name="robot0_torso_center" pos="0 0 0" size="0.01"/>
          <body name="robot0_r_link0" pos="0.05 -0.26 0.25" quat="0.70710678 0.70710678 0 0" childclass="robot0_arm">
            <site name="robot0_right_center" pos="0 0 0" size="0.01"/>
            <geom name="robot0_r_link0_geom" fromto="0 0 0.03 0 0 0.2" size="0.07"/>
            <body name="robot0_r_link1" pos="0 0 0.333">
              <inertial pos="3.875e-3 2.081e-3 -4.762e-2" mass="4.970684" diaginertia="0.70337 0.70661 0.009117"/>
              <joint name="robot0_r_shoulder_pitch" range="-2.8973 2.8973"/>
              <geom name="robot0_r_link1_geom" fromto="0 0 -0.13 0 0 0" size="0.06"/>
              <body name="robot0_r_link2" pos="0 0 0" quat="0.70710678 -0.70710678 0 0">
                <inertial pos="-3.141e-3 -2.872e-2 3.495e-3" mass="0.646926" diaginertia="7.962e-3 2.811e-2 2.5995e-2"/>
                <joint name="robot0_r_shoulder_roll" range="-1.7628 1.7628"/>
                <geom name="robot0_r_link2_geom" fromto="0 0 0 0 -0.2 0" size="0.06"/>
                <body name="robot0_r_link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0">
                  <inertial pos="2.7518e-2 3.9252e-2 -6.6502e-2" mass="3.228604" diaginertia="3.7242e-2 3.6155e-2 1.083e-2"/>
                  <joint name="robot0_r_shoulder_yaw" range="-2.8973 2.8973"/>
                  <geom name="robot0_r_link3_geom" fromto="0 0 -0.12 0.0825 0 0" size="0.055"/>
                  <body name="robot0_r_link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0">
                    <inertial pos="-5.317e-2 1.04419e-1 2.7454e-2" mass="3.587895" diaginertia="2.5853e-2 1.9552e-2 2.8323e-2"/>
                    <joint name="robot0_r_elbow_pitch" range="-3.0718 -0.0698"/>
                    <geom name="robot0_r_link4_geom" fromto="0 0 0 -0.0825 0.25 0" size="0.055"/>
                    <body name="robot0_r_link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0">
                      <inertial pos="-1.1953e-2 4.1065e-2 -3.8437e-2" mass="1.225946" diaginertia="3.5549e-2 2.9474e-2 8.627e-3"/>
                      <joint name="robot0_r_wrist_yaw" class="robot0_wrist" range="-2.8973 2.8973"/>
                      <geom name="robot0_r_link5_geom" fromto="0 0 -0.25 0 0 0" size="0.05"/>
                      <body name="robot0_r_link6" pos="0 0 0" quat="0.70710678 0.70710678 0 0">
                        <inertial pos="6.0149e-2 -1.4117e-2 -1.0517e-2" mass="1.666555" diaginertia="1.964e-3 4.354e-3 5.433e-3"/>
                        <joint name="robot0_r_wrist_roll" class="robot0_wrist" range="-0.0175 3.7525"/>
                        <geom name="robot0_r_link6_geom" fromto="0 0 0 0.088 0 0" size="0.045"/>
                        <body name="robot0_r_link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0">
                          <inertial pos="1.0517e-2 -4.252e-3 6.1597e-2" mass="0.735522" diaginertia="1.2516e-2 1.0027e-2 4.815e-3"/>
                          <joint name="robot0_r_wrist_pitch" class="robot0_wrist" range="-2.8973 2.8973"/>
                          <geom name="robot0_r_link7_geom" type="cylinder" fromto="0 0 0 0 0 0.107" size="0.04"/>
                          <body name="robot0_right_hand" pos="0 0 0.107" quat="0.92387953 0 0 -0.38268343">
                            <body name="gripper0_right_right_gripper">
                              <inertial pos="0 0 0.03" mass="0.73" diaginertia="0.00265 0.00032 0.00253"/>
                              <geom name="gripper0_right_hand_geom" type="box" pos="0 0 0.03" size="0.02 0.1 0.03" rgba="0.95 0.95 0.95 1"/>
                              <body name="gripper0_right_eef" pos="0 0 0.1034">
                                <site name="gripper0_right_grip_site" pos="0 0 0" size="0.005" rgba="1 0 0 0.5"/>
                                <site name="gripper0_right_grip_site_cylinder" type="cylinder" pos="0 0 0" size="0.002 0.2" rgba="0 1 0 0.3"/>
                              </body>
                              <body name="gripper0_right_leftfinger" pos="0 0.0065 0.0584">
                                <inertial pos="0 0 0.0225" mass="0.015" diaginertia="2.7e-6 3.0e-6 6.8e-7"/>
                                <joint name="gripper0_right_finger_joint1" class="finger" range="0 0.04"/>
                                <geom name="gripper0_right_finger1_pad" class="finger"/>
                              </body>
                              <body name="gripper0_right_rightfinger" pos="0 -0.0065 0.0584">
                                <inertial pos="0 0 0.0225" mass="0.015" diaginertia="2.7e-6 3.0e-6 6.8e-7"/>
                                <joint name="gripper0_right_finger_joint2" class="finger" range="-0.04 0"/>
                                <geom name="gripper0_right_finger2_pad" class="finger"/>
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
          <body name="robot0_l_link0" pos="0.05 0.26 0.25" quat="0.70710678 -0.70710678 0 0" childclass="robot0_arm">
            <site name="robot0_left_center" pos="0 0 0" size="0.01"/>
            <geom name="robot0_l_link0_geom" fromto="0 0 0.03 0 0 0.2" size="0.07"/>
            <body name="robot0_l_link1" pos="0 0 0.333">
              <inertial pos="3.875e-3 2.081e-3 -4.762e-2" mass="4.970684" diaginertia="0.70337 0.70661 0.009117"/>
              <joint name="robot0_l_shoulder_pitch" range="-2.8973 2.8973"/>
              <geom name="robot0_l_link1_geom" fromto="0 0 -0.13 0 0 0" size="0.06"/>
              <body name="robot0_l_link2" pos="0 0 0" quat="0.70710678 -0.70710678 0 0">
                <inertial pos="-3.141e-3 -2.872e-2 3.495e-3" mass="0.646926" diaginertia="7.962e-3 2.811e-2 2.5995e-2"/>
                <joint name="robot0_l_shoulder_roll" range="-1.7628 1.7628"/>
                <geom name="robot0_l_link2_geom" fromto="0 0 0 0 -0.2 0" size="0.06"/>
                <body name="robot0_l_link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0">
                  <inertial pos="2.7518e-2 3.9252e-2 -6.6502e-2" mass="3.228604" diaginertia="3.7242e-2 3.6155e-2 1.083e-2"/>
                  <joint name="robot0_l_shoulder_yaw" range="-2.8973 2.8973"/>
                  <geom name="robot0_l_link3_geom" fromto="0 0 -0.12 0.0825 0 0" size="0.055"/>
                  <body name="robot0_l_link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0">
                    <inertial pos="-5.317e-2 1.04419e-1 2.7454e-2" mass="3.587895" diaginertia="2.5853e-2 1.9552e-2 2.8323e-2"/>
                    <joint name="robot0_l_elbow_pitch" range="-3.0718 -0.0698"/>
                    <geom name="robot0_l_link4_geom" fromto="0 0 0 -0.0825 0.25 0" size="0.055"/>
                    <body name="robot0_l_link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0">
                      <inertial pos="-1.1953e-2 4.1065e-2 -3.8437e-2" mass="1.225946" diaginertia="3.5549e-2 2.9474e-2 8.627e-3"/>
                      <joint name="robot0_l_wrist_yaw" class="robot0_wrist" range="-2.8973 2.8973"/>
                      <geom name="robot0_l_link5_geom" fromto="0 0 -0.25 0 0 0" size="0.05"/>
                      <body name="robot0_l_link6" pos="0 0 0" quat="0.70710678 0.70710678 0 0">
                        <inertial pos="6.0149e-2 -1.4117e-2 -1.0517e-2" mass="1.666555" diaginertia="1.964e-3 4.354e-3 5.433e-3"/>
                        <joint name="robot0_l_wrist_roll" class="robot0_wrist" range="-0.0175 3.7525"/>
                        <geom name="robot0_l_link6_geom" fromto="0 0 0 0.088 0 0" size="0.045"/>
                        <body name="robot0_l_link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0">
                          <inertial pos="1.0517e-2 -4.252e-3 6.1597e-2" mass="0.735522" diaginertia="1.2516e-2 1.0027e-2 4.815e-3"/>
                          <joint name="robot0_l_wrist_pitch" class="robot0_wrist" range="-2.8973 2.8973"/>
                          <geom name="robot0_l_link7_geom" type="cylinder" fromto="0 0 0 0 0 0.107" size="0.04"/>
                          <body name="robot0_left_hand" pos="0 0 0.107" quat="0.92387953 0 0 -0.38268343">
                            <body name="gripper0_left_left_gripper">
                              <inertial pos="0 0 0.03" mass="0.73" diaginertia="0.00265 0.00032 0.00253"/>
                              <geom name="gripper0_left_hand_geom" type="box" pos="0 0 0.03" size="0.02 0.1 0.03" rgba="0.95 0.95 0.95 1"/>
                              <body name="gripper0_left_eef" pos="0 0 0.1034">
                                <site name="gripper0_left_grip_site" pos="0 0 0" size="0.005" rgba="1 0 0 0.5"/>
                                <site name="gripper0_left_grip_site_cylinder" type="cylinder" pos="0 0 0" size="0.002 0.2" rgba="0 1 0 0.3"/>
                              </body>
                              <body name="gripper0_left_leftfinger" pos="0 0.0065 0.0584">
                                <inertial pos="0 0 0.0225" mass="0.015" diaginertia="2.7e-6 3.0e-6 6.8e-7"/>
                                <joint name="gripper0_left_finger_joint1" class="finger" range="0 0.04"/>
                                <geom name="gripper0_left_finger1_pad" class="finger"/>
                              </body>
                              <body name="gripper0_left_rightfinger" pos="0 -0.0065 0.0584">
                                <inertial pos="0 0 0.0225" mass="0.015" diaginertia="2.7e-6 3.0e-6 6.8e-7"/>
                                <joint name="gripper0_left_finger_joint2" class="finger" range="-0.04 0"/>
                                <geom name="gripper0_left_finger2_pad" class="finger"/>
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
    </body>
  </worldbody>
  <actuator>
    <velocity name="mobilebase0_actuator_mobile_forward" joint="mobilebase0_joint_mobile_forward" kv="1500"
              ctrllimited="true" ctrlrange="-1 1" forcelimited="true" forcerange="-600 600"/>
    <velocity name="mobilebase0_actuator_mobile_side" joint="mobilebase0_joint_mobile_side" kv="1500"
              ctrllimited="true" ctrlrange="-1 1" forcelimited="true" forcerange="-600 600"/>
    <velocity name="mobilebase0_actuator_mobile_yaw" joint="mobilebase0_joint_mobile_yaw" kv="1000"
              ctrllimited="true" ctrlrange="-1.5 1.5" forcelimited="true" forcerange="-600 600"/>
    <motor name="robot0_torso_waist_yaw" joint="robot0_torso_waist_yaw" ctrllimited="true" ctrlrange="-150 150"/>
    <motor name="robot0_torso_waist_pitch" joint="robot0_torso_waist_pitch" ctrllimited="true" ctrlrange="-150 150"/>
    <motor name="robot0_r_shoulder_pitch" joint="robot0_r_shoulder_pitch" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_r_shoulder_roll" joint="robot0_r_shoulder_roll" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_r_shoulder_yaw" joint="robot0_r_shoulder_yaw" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_r_elbow_pitch" joint="robot0_r_elbow_pitch" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_r_wrist_yaw" joint="robot0_r_wrist_yaw" ctrllimited="true" ctrlrange="-12 12"/>
    <motor name="robot0_r_wrist_roll" joint="robot0_r_wrist_roll" ctrllimited="true" ctrlrange="-12 12"/>
    <motor name="robot0_r_wrist_pitch" joint="robot0_r_wrist_pitch" ctrllimited="true" ctrlrange="-12 12"/>
    <motor name="robot0_l_shoulder_pitch" joint="robot0_l_shoulder_pitch" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_l_shoulder_roll" joint="robot0_l_shoulder_roll" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_l_shoulder_yaw" joint="robot0_l_shoulder_yaw" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_l_elbow_pitch" joint="robot0_l_elbow_pitch" ctrllimited="true" ctrlrange="-87 87"/>
    <motor name="robot0_l_wrist_yaw" joint="robot0_l_wrist_yaw" ctrllimited="true" ctrlrange="-12 12"/>
    <motor name="robot0_l_wrist_roll" joint="robot0_l_wrist_roll" ctrllimited="true" ctrlrange="-12 12"/>
    <motor name="robot0_l_wrist_pitch" joint="robot0_l_wrist_pitch" ctrllimited="true" ctrlrange="-12 12"/>
    <position name="gripper0_right_gripper_finger_joint1" joint="gripper0_right_finger_joint1" kp="800"
              ctrllimited="true" ctrlrange="0 0.04" forcelimited="true" forcerange="-70 70"/>
    <position name="gripper0_right_gripper_finger_joint2" joint="gripper0_right_finger_joint2" kp="800"
              ctrllimited="true" ctrlrange="-0.04 0" forcelimited="true" forcerange="-70 70"/>
    <position name="gripper0_left_gripper_finger_joint1" joint="gripper0_left_finger_joint1" kp="800"
              ctrllimited="true" ctrlrange="0 0.04" forcelimited="true" forcerange="-70 70"/>
    <position name="gripper0_left_gripper_finger_joint2" joint="gripper0_left_finger_joint2" kp="800"
              ctrllimited="true" ctrlrange="-0.04 0" forcelimited="true" forcerange="-70 70"/>
  </actuator>

  <keyframe>
    <!-- base at the origin, torso slightly bent, arms bent forward, fingers open -->
    <key name="home" qpos="0 0 0  0.1 0.2  0.3 -0.6 0.2 -1.9 0.1 1.4 0.5  0.04 -0.04  -0.3 -0.6 -0.2 -1.9 -0.1 1.4 -0.5  0.04 -0.04"/>
  </keyframe>
</mujoco>
