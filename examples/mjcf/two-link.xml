<!-- A two-link arm hanging from a shoulder, both hinges about y, each driven by a position servo
     (ctrlrange in rad). A fixed tendon measures the sum of the two angles, the hand's direction.
     Masses are point-like at the links' ends (inertial), so the statics have closed forms:
     at rest with the elbow straight, the shoulder servo holds m_tot g l sin q. -->
<mujoco model="two-link">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="implicitfast" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="upper" pos="0 0 1">
      <joint name="shoulder" type="hinge" axis="0 1 0" damping="0.02" limited="true" range="-2 2"/>
      <inertial pos="0 0 -0.3" mass="1" diaginertia="1e-4 1e-4 1e-4"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.02" mass="0" contype="0" conaffinity="0"/>
      <body name="fore" pos="0 0 -0.3">
        <joint name="elbow" type="hinge" axis="0 1 0" damping="0.02" limited="true" range="-2 2"/>
        <inertial pos="0 0 -0.25" mass="0.5" diaginertia="1e-4 1e-4 1e-4"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.25" size="0.015" mass="0" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="hand_angle">
      <joint joint="shoulder" coef="1"/>
      <joint joint="elbow" coef="1"/>
    </fixed>
  </tendon>
  <actuator>
    <position name="shoulder_servo" joint="shoulder" kp="8" kv="0.3" ctrllimited="true" ctrlrange="-1 1"/>
    <position name="elbow_servo" joint="elbow" kp="2" kv="0.05" ctrllimited="true" ctrlrange="-0.5 1.5"/>
  </actuator>
</mujoco>
