<!-- Acrobot (Spong; Sutton & Barto's parameters), the simulator beside lab/systems/acrobot.py.

  shoulder: θ₁ about +y at the fixed pivot, 0 = link 1 hanging down; elbow: θ₂ of link 2 relative to link 1.
  Links 1 m long, 1 kg, centres of mass at 0.5 m, inertia about the centre 1 kg m² (the hinge axis).
  Only the elbow is actuated, |τ| ≤ 1 N m. RK4 at 50 ms: 4 substeps per 0.2-s sample, as the numpy model.
  The numpy model also clips the velocities to 4π and 9π rad/s; this one does not.
-->
<mujoco model="acrobot">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.05" integrator="RK4" gravity="0 0 -9.8"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light name="top" pos="0 -3 3" dir="0 1 -1"/>
    <!-- drawn only (no contacts, inertia given): a mount plate behind the pivot, so that the base stays in sight -->
    <geom name="mount" type="box" pos="0 0.16 0" size="0.3 0.02 0.3" rgba="0.45 0.45 0.5 1"/>
    <geom name="pivot" type="cylinder" pos="0 0.07 0" euler="1.5708 0 0" size="0.11 0.07" rgba="0.2 0.2 0.25 1"/>
    <geom name="line" type="box" pos="0 0.1 1.0" size="2.1 0.005 0.005" rgba="0.2 0.7 0.3 1"/>
    <body name="link1" pos="0 0 0">
      <joint name="shoulder" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 -0.5" mass="1.0" diaginertia="1.0 1.0 1.0"/>
      <geom name="link1" type="capsule" fromto="0 0 0 0 0 -1.0" size="0.07" rgba="0.25 0.45 0.75 1"/>
      <body name="link2" pos="0 0 -1.0">
        <joint name="elbow" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 -0.5" mass="1.0" diaginertia="1.0 1.0 1.0"/>
        <geom name="link2" type="capsule" fromto="0 0 0 0 0 -1.0" size="0.07" rgba="0.85 0.45 0.25 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="elbow" joint="elbow" gear="1" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
</mujoco>
