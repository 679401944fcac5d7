<!-- Planar quadrotor (Crazyflie 2 class) in the x-z plane, the simulator beside lab/systems/planar_quadrotor.py.

  x, z: slides along world x and z (z = 0 at the hover height; gravity acts, the thrusts hold it);
  pitch: hinge about +y, positive tilts the body z axis (the thrust) towards +x.
  Mass 0.027 kg, pitch inertia 2.3951e-5 kg m²; rotors at ±0.046 m on the body x axis, each a
  thrust 0 … 0.15 N along the body z axis (site-frame motors). Ts = 0.01 s with RK4, as the numpy model.
-->
<mujoco model="planar_quadrotor">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light name="top" pos="0 -1 2" dir="0 1 -1"/>
    <body name="quad" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="0.027" diaginertia="2.3951e-5 2.3951e-5 3.2347e-5"/>
      <geom name="body" type="box" size="0.015 0.015 0.006" rgba="0.2 0.2 0.25 1"/>
      <geom name="arm" type="capsule" fromto="-0.046 0 0 0.046 0 0" size="0.003" rgba="0.4 0.4 0.45 1"/>
      <geom name="rotor1" type="cylinder" pos="-0.046 0 0.005" size="0.02 0.002" rgba="0.85 0.3 0.2 0.8"/>
      <geom name="rotor2" type="cylinder" pos="0.046 0 0.005" size="0.02 0.002" rgba="0.2 0.5 0.85 0.8"/>
      <site name="rotor1" pos="-0.046 0 0"/>
      <site name="rotor2" pos="0.046 0 0"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="T1" site="rotor1" gear="0 0 1 0 0 0" ctrlrange="0 0.15" ctrllimited="true"/>
    <motor name="T2" site="rotor2" gear="0 0 1 0 0 0" ctrlrange="0 0.15" ctrllimited="true"/>
  </actuator>
</mujoco>
