<!-- A simple pendulum: a 1 kg point-like bob 1 m below a frictionless hinge,
     on a massless rod, driven by a torque motor. Small-oscillation period
     2*pi*sqrt(l/g) = 2.00607 s for l = 1 m, g = 9.81 m/s^2. -->
<mujoco model="pendulum">
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="pole" pos="0 0 1.5">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0" armature="0"/>
      <!-- the rod is visual only: no mass -->
      <geom name="rod" type="capsule" fromto="0 0 0 0 0 -1" size="0.005" mass="0" contype="0" conaffinity="0"/>
      <geom name="bob" type="sphere" pos="0 0 -1" size="0.005" mass="1" contype="0" conaffinity="0"/>
      <site name="tip" pos="0 0 -1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="torque" joint="hinge" ctrllimited="true" ctrlrange="-20 20"/>
  </actuator>
  <keyframe>
    <key name="tilted" qpos="0.05"/>
  </keyframe>
</mujoco>
