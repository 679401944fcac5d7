<!-- Two oscillating masses (do-mpc's discrete example), the scene beside lab/systems/oscillating_masses.py.

  slide_1, slide_2: the masses' displacements from rest along the world x axis (rest at x = -1.5 m and x = +1.5 m).
  wall - spring - mass 1 - spring - mass 2 - spring - wall: m = 1 kg, k = 1 N/m. The wall springs are the joints'
  stiffness; the spring between the masses is the fixed tendon `coupling` (length q2 - q1, rest length 0).
  Its free response over Ts = 0.5 s is do-mpc's A (RK4 at 5 ms). The actuator pushes mass 2; do-mpc's B is not
  that force's zero-order hold (see the plant's docstring), so the lab steps the numpy model and shows its states
  here.
-->
<mujoco model="oscillating_masses">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.005" integrator="RK4" gravity="0 0 0"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light name="top" pos="0 -3 4" dir="0 0.6 -0.8"/>
    <geom name="rail" type="box" pos="0 0 -0.22" size="3.5 0.06 0.02" rgba="0.45 0.45 0.5 1"/>
    <geom name="wall_left" type="box" pos="-3.55 0 0.1" size="0.05 0.4 0.45" rgba="0.35 0.35 0.38 1"/>
    <geom name="wall_right" type="box" pos="3.55 0 0.1" size="0.05 0.4 0.45" rgba="0.35 0.35 0.38 1"/>
    <geom name="rest_1" type="box" pos="-1.5 0 -0.19" size="0.02 0.08 0.01" rgba="0.2 0.2 0.2 1"/>
    <geom name="rest_2" type="box" pos="1.5 0 -0.19" size="0.02 0.08 0.01" rgba="0.2 0.2 0.2 1"/>
    <body name="mass_1" pos="-1.5 0 0.1">
      <joint name="slide_1" type="slide" axis="1 0 0" stiffness="1" springref="0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom name="mass_1" type="box" size="0.3 0.3 0.3" rgba="0.25 0.45 0.75 1"/>
    </body>
    <body name="mass_2" pos="1.5 0 0.1">
      <joint name="slide_2" type="slide" axis="1 0 0" stiffness="1" springref="0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom name="mass_2" type="box" size="0.3 0.3 0.3" rgba="0.85 0.6 0.3 1"/>
    </body>
  </worldbody>
  <tendon>
    <fixed name="coupling" stiffness="1" springlength="0">
      <joint joint="slide_2" coef="1"/>
      <joint joint="slide_1" coef="-1"/>
    </fixed>
  </tendon>
  <actuator>
    <motor name="force" joint="slide_2" gear="1" ctrlrange="-0.5 0.5" ctrllimited="true"/>
  </actuator>
</mujoco>
