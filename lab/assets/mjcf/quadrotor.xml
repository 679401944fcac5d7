<!-- Quadrotor (Crazyflie 2 class), the simulator beside lab/systems/quadrotor.py.

  Joints x, y, z (slides along the world axes; z = 0 at the hover height), then yaw (about z), pitch
  (about y) and roll (about x), applied in that order: R = Rz(ψ) Ry(θ) Rx(φ), the numpy model's ZYX
  Euler angles, and the joint velocities are their rates. Mass 0.027 kg, inertia diag(2.3951, 2.3951,
  3.2347)e-5 kg m². Rotors in "+" layout at 0.046 m: 1 on +x, 2 on +y, 3 on −x, 4 on −y; each a thrust
  0 … 0.15 N along the body z axis and a yaw torque ±0.006 m × thrust (1, 3 counter-clockwise; 2, 4
  clockwise), as site-frame motors. Ts = 0.01 s with RK4, as the numpy model.
-->
<mujoco model="quadrotor">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light name="top" pos="0 -1 2" dir="0 1 -1"/>
    <body name="quad" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0"/>
      <joint name="roll" type="hinge" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="0.027" diaginertia="2.3951e-5 2.3951e-5 3.2347e-5"/>
      <geom name="body" type="box" size="0.015 0.015 0.006" rgba="0.2 0.2 0.25 1"/>
      <geom name="arm_x" type="capsule" fromto="-0.046 0 0 0.046 0 0" size="0.003" rgba="0.4 0.4 0.45 1"/>
      <geom name="arm_y" type="capsule" fromto="0 -0.046 0 0 0.046 0" size="0.003" rgba="0.4 0.4 0.45 1"/>
      <geom name="rotor1" type="cylinder" pos="0.046 0 0.005" size="0.02 0.002" rgba="0.85 0.3 0.2 0.8"/>
      <geom name="rotor2" type="cylinder" pos="0 0.046 0.005" size="0.02 0.002" rgba="0.3 0.3 0.35 0.8"/>
      <geom name="rotor3" type="cylinder" pos="-0.046 0 0.005" size="0.02 0.002" rgba="0.3 0.3 0.35 0.8"/>
      <geom name="rotor4" type="cylinder" pos="0 -0.046 0.005" size="0.02 0.002" rgba="0.3 0.3 0.35 0.8"/>
      <site name="rotor1" pos="0.046 0 0"/>
      <site name="rotor2" pos="0 0.046 0"/>
      <site name="rotor3" pos="-0.046 0 0"/>
      <site name="rotor4" pos="0 -0.046 0"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="T1" site="rotor1" gear="0 0 1 0 0 0.006" ctrlrange="0 0.15" ctrllimited="true"/>
    <motor name="T2" site="rotor2" gear="0 0 1 0 0 -0.006" ctrlrange="0 0.15" ctrllimited="true"/>
    <motor name="T3" site="rotor3" gear="0 0 1 0 0 0.006" ctrlrange="0 0.15" ctrllimited="true"/>
    <motor name="T4" site="rotor4" gear="0 0 1 0 0 -0.006" ctrlrange="0 0.15" ctrllimited="true"/>
  </actuator>
</mujoco>
