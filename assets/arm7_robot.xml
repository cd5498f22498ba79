<!--
  arm7_robot: a 7-DoF torque-controlled arm with the kinematics and dynamics
  of the Franka Emika Panda, written for mjcontrol from published numbers.
  The robot alone, to be included by a scene: arm7.xml (the arm on a floor)
  and arm7_tabletop.xml (the arm beside a table with objects on it).

  Kinematics: Franka's published modified (Craig) DH parameters,
    joint  a [m]     d [m]   alpha [rad]
      1    0         0.333    0
      2    0         0        -pi/2
      3    0         0.316    pi/2
      4    0.0825    0        pi/2
      5   -0.0825    0.384   -pi/2
      6    0         0        pi/2
      7    0.088     0        pi/2
    flange 0         0.107    0
  Each link body i sits at pos = (a, -d sin(alpha), d cos(alpha)) with
  quat = (cos(alpha/2), sin(alpha/2), 0, 0) in link i-1, and rotates about
  its own z axis.

  Dynamics: link masses, centres of mass and inertia tensors (about the
  centre of mass, in the link frame) from the identification of
    C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca,
    "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of
    Feasible Parameters Using Penalty-Based Optimization",
    IEEE Robotics and Automation Letters 4(4), 2019,
  as published with Franka's robot description. MJCF fullinertia order is
  Ixx Iyy Izz Ixy Ixz Iyz.

  Limits: Franka's published joint position limits, and torque limits of
  87 Nm (joints 1-4) and 12 Nm (joints 5-7) as the motors' ctrlrange.

  Armature (reflected rotor inertia): not published by Franka; 0.5 kg m^2
  for the large drives and 0.1 kg m^2 for the wrist are values typical of
  harmonic-drive joints, and they keep robosuite's velocity PID, which acts
  once per 2 ms step without knowledge of the inertia, stable at its shipped
  gains (kp*dt/I < 2 per joint). Damping 0.1 Nms/rad is a small viscous loss.

  Geometry: primitive capsules along the links, for looks only (no
  collisions between links; masses come from the inertial elements).
-->
<mujoco model="arm7_robot">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="Euler"/>

  <default>
    <joint type="hinge" axis="0 0 1" damping="0.1" armature="0.5"/>
    <geom type="capsule" contype="0" conaffinity="0" rgba="0.92 0.92 0.95 1"/>
    <default class="wrist">
      <joint armature="0.1"/>
    </default>
  </default>

  <worldbody>
    <body name="link0">
      <geom name="link0_geom" fromto="0 0 0.03 0 0 0.2" size="0.07"/>
      <!-- The arm's base frame, as robosuite names it (robot0_right_center
           in its models): the frame of operational space goals in "base". -->
      <site name="right_center" size="0.01"/>
      <body name="link1" pos="0 0 0.333">
        <inertial pos="3.875e-3 2.081e-3 -4.762e-2" mass="4.970684"
                  fullinertia="0.70337 0.70661 0.009117 -1.39e-4 6.772e-3 1.9169e-2"/>
        <joint name="joint1" range="-2.8973 2.8973"/>
        <geom name="link1_geom" fromto="0 0 -0.13 0 0 0" size="0.06"/>
        <body name="link2" quat="0.70710678 -0.70710678 0 0">
          <inertial pos="-3.141e-3 -2.872e-2 3.495e-3" mass="0.646926"
                    fullinertia="7.962e-3 2.811e-2 2.5995e-2 -3.925e-3 1.0254e-2 7.04e-4"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom name="link2_geom" fromto="0 0 0 0 -0.2 0" size="0.06"/>
          <body name="link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0">
            <inertial pos="2.7518e-2 3.9252e-2 -6.6502e-2" mass="3.228604"
                      fullinertia="3.7242e-2 3.6155e-2 1.083e-2 -4.761e-3 -1.1396e-2 -1.2805e-2"/>
            <joint name="joint3" range="-2.8973 2.8973"/>
            <geom name="link3_geom" fromto="0 0 -0.12 0.0825 0 0" size="0.055"/>
            <body name="link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0">
              <inertial pos="-5.317e-2 1.04419e-1 2.7454e-2" mass="3.587895"
                        fullinertia="2.5853e-2 1.9552e-2 2.8323e-2 7.796e-3 -1.332e-3 8.641e-3"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom name="link4_geom" fromto="0 0 0 -0.0825 0.25 0" size="0.055"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0">
                <inertial pos="-1.1953e-2 4.1065e-2 -3.8437e-2" mass="1.225946"
                          fullinertia="3.5549e-2 2.9474e-2 8.627e-3 -2.117e-3 -4.037e-3 2.29e-4"/>
                <joint name="joint5" class="wrist" range="-2.8973 2.8973"/>
                <geom name="link5_geom" fromto="0 0 -0.25 0 0 0" size="0.05"/>
                <body name="link6" quat="0.70710678 0.70710678 0 0">
                  <inertial pos="6.0149e-2 -1.4117e-2 -1.0517e-2" mass="1.666555"
                            fullinertia="1.964e-3 4.354e-3 5.433e-3 1.09e-4 -1.158e-3 3.41e-4"/>
                  <joint name="joint6" class="wrist" range="-0.0175 3.7525"/>
                  <geom name="link6_geom" fromto="0 0 0 0.088 0 0" size="0.045"/>
                  <body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0">
                    <inertial pos="1.0517e-2 -4.252e-3 6.1597e-2" mass="0.735522"
                              fullinertia="1.2516e-2 1.0027e-2 4.815e-3 -4.28e-4 -1.196e-3 -7.41e-4"/>
                    <joint name="joint7" class="wrist" range="-2.8973 2.8973"/>
                    <geom name="link7_geom" type="cylinder" fromto="0 0 0 0 0 0.107" size="0.04"/>
                    <site name="flange" pos="0 0 0.107" size="0.01"/>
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
    <motor name="torq_j1" joint="joint1" ctrlrange="-87 87"/>
    <motor name="torq_j2" joint="joint2" ctrlrange="-87 87"/>
    <motor name="torq_j3" joint="joint3" ctrlrange="-87 87"/>
    <motor name="torq_j4" joint="joint4" ctrlrange="-87 87"/>
    <motor name="torq_j5" joint="joint5" ctrlrange="-12 12"/>
    <motor name="torq_j6" joint="joint6" ctrlrange="-12 12"/>
    <motor name="torq_j7" joint="joint7" ctrlrange="-12 12"/>
  </actuator>

</mujoco>
