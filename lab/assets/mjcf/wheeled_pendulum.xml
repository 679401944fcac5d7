<!-- Wheeled inverted pendulum, the simulator beside lab/systems/wheeled_pendulum.py.

  drive: the wheels' position x along the world x axis (the axle at the wheel radius above the floor); tilt: the
  body's angle θ about +y at the axle, 0 = upright, positive leans its top towards +x. The base carries the two
  wheels' equivalent mass 2 m_w + 2 J_w / r² = 1.5 kg (m_w = 0.5 kg, r = 0.05 m, J_w = m_w r² / 2): rolling
  without slipping, their spin is a function of x, and its inertia is counted in the base's mass (the wheels are
  drawn on the base and do not turn). The body: 3.0 kg, its centre of mass c = 0.3 m above the axle, inertia
  J_p = m_p (b² + c²) / 12 = 0.0325 kg m² about it (b = 0.2 m). The torque τ of both wheels is ctrl, |τ| ≤ 5 N m,
  acting on x as the force 2τ / r (gear 40). No friction, no contacts. Ts = 0.01 s with RK4, as the numpy model.
-->
<mujoco model="wheeled_pendulum">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light name="top" pos="0 -2 3" dir="0 1 -1"/>
    <geom name="floor" type="box" pos="0 0 -0.005" size="0.6 0.25 0.005" rgba="0.78 0.78 0.8 1"/>
    <geom name="line" type="box" pos="0 0 0.0005" size="0.6 0.005 0.001" rgba="0.4 0.4 0.45 1"/>
    <geom name="origin" type="box" pos="0 0 0.001" size="0.005 0.25 0.001" rgba="0.85 0.6 0.3 1"/>
    <body name="base" pos="0 0 0.05">
      <joint name="drive" type="slide" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="1.5" diaginertia="0.001 0.001 0.001"/>
      <geom name="axle" type="capsule" fromto="0 -0.12 0 0 0.12 0" size="0.008" rgba="0.3 0.3 0.3 1"/>
      <geom name="wheel_left" type="cylinder" fromto="0 0.10 0 0 0.14 0" size="0.05" rgba="0.15 0.15 0.15 1"/>
      <geom name="wheel_right" type="cylinder" fromto="0 -0.14 0 0 -0.10 0" size="0.05" rgba="0.15 0.15 0.15 1"/>
      <geom name="hub_left" type="box" pos="0 0.142 0" size="0.04 0.003 0.006" rgba="0.85 0.6 0.3 1"/>
      <geom name="hub_right" type="box" pos="0 -0.142 0" size="0.04 0.003 0.006" rgba="0.85 0.6 0.3 1"/>
      <body name="body" pos="0 0 0">
        <joint name="tilt" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0.3" mass="3.0" diaginertia="0.0325 0.0325 0.01"/>
        <geom name="body" type="box" pos="0 0 0.3" size="0.1 0.07 0.3" rgba="0.25 0.45 0.75 1"/>
        <geom name="head" type="sphere" pos="0 0 0.62" size="0.04" rgba="0.85 0.6 0.3 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="torque" joint="drive" gear="40" ctrlrange="-5 5" ctrllimited="true"/>
  </actuator>
</mujoco>
