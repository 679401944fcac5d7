<!-- The cart-pole's cart with its pole removed, the scene beside lab/systems/cart.py.

  slider: the cart's position x along the world x axis. Cart 1.0 kg, no friction, no contacts; Ts = 0.02 s with the
  force held (MuJoCo's RK4 of a double integrator is exact). The force F is ctrl, |F| <= 10 N.
-->
<mujoco model="cart">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.8"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light name="top" pos="0 -2 3" dir="0 1 -1"/>
    <geom name="track" type="box" pos="0 0 -0.06" size="2.6 0.02 0.01" rgba="0.45 0.45 0.5 1"/>
    <!-- marks every 0.5 m along the track (drawn only): the cart's motion reads against them -->
    <replicate count="11" offset="0.5 0 0">
      <geom name="mark" type="box" pos="-2.5 0 -0.045" size="0.006 0.04 0.006" rgba="0.15 0.15 0.15 1"/>
    </replicate>
    <geom name="origin" type="box" pos="0 0 -0.045" size="0.01 0.05 0.01" rgba="0.2 0.2 0.2 1"/>
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="1.0" diaginertia="0.01 0.01 0.01"/>
      <!-- drawn taller than a flat slab, on the track (its mass and inertia are the inertial's) -->
      <geom name="cart" type="box" pos="0 0 0.04" size="0.25 0.12 0.1" rgba="0.25 0.45 0.75 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="force" joint="slider" gear="1" ctrlrange="-10 10" ctrllimited="true"/>
  </actuator>
</mujoco>
