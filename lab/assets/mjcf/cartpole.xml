<!-- Cart-pole (Barto, Sutton & Anderson; Gymnasium's parameters), the simulator beside lab/systems/cartpole.py.

  slider: the cart's position x along the world x axis; hinge: the pole's angle θ about +y, 0 = upright,
  positive tilts the pole's top towards +x. Cart 1.0 kg; pole a uniform rod, 0.1 kg, 1.0 m long
  (half-length l = 0.5 m), inertia about its centre m (2l)² / 12. No friction, no contacts.
  Ts = 0.02 s with RK4, as the numpy model. The force F is ctrl, |F| ≤ 10 N.
-->
<mujoco model="cartpole">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.8"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light name="top" pos="0 -2 3" dir="0 1 -1"/>
    <geom name="track" type="box" pos="0 0 -0.06" size="2.6 0.02 0.01" rgba="0.45 0.45 0.5 1"/>
    <!-- marks every 0.5 m along the track (drawn only): the cart's motion reads against them -->
    <geom name="origin" type="box" pos="0 0 -0.045" size="0.01 0.05 0.01" rgba="0.2 0.2 0.2 1"/>
    <replicate count="11" offset="0.5 0 0">
      <geom name="mark" type="box" pos="-2.5 0 -0.045" size="0.006 0.04 0.006" rgba="0.15 0.15 0.15 1"/>
    </replicate>
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="1.0" diaginertia="0.01 0.01 0.01"/>
      <geom name="cart" type="box" size="0.2 0.12 0.05" rgba="0.25 0.45 0.75 1"/>
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.008333333333 0.008333333333 1e-6"/>
        <geom name="pole" type="capsule" fromto="0 0 0 0 0 1.0" size="0.02" rgba="0.85 0.6 0.3 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="force" joint="slider" gear="1" ctrlrange="-10 10" ctrllimited="true"/>
  </actuator>
</mujoco>
