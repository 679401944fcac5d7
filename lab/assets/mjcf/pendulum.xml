<!-- DC-motor inverted pendulum (Buşoniu et al. 2010), the simulator beside lab/systems/pendulum.py.

  hinge angle 0 = pointing up; positive rotation about +y.
  Inertia about the hinge: J = I_com + m l² = 9.398e-5 + 0.055 · 0.042² = 1.91e-4 kg m².
  Joint damping: b + K²/R = 3e-6 + 0.0536² / 9.5 = 3.054168e-4 N m s/rad (viscous friction + back-EMF).
  Motor gear: K/R = 0.0536 / 9.5 = 5.642105e-3 N m/V, so ctrl is the voltage u ∈ [−3, 3] V.
  Ts = 0.005 s with RK4, as the numpy model. The numpy model also saturates α̇ to ±15π; this one does not.
-->
<mujoco model="pendulum">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.005" integrator="RK4" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light name="top" pos="0 -0.3 0.4" dir="0 1 -1"/>
    <geom name="base" type="box" pos="0 0.012 -0.03" size="0.02 0.006 0.04" rgba="0.35 0.35 0.4 1"/>
    <geom name="motor" type="cylinder" pos="0 0.004 0" euler="1.5708 0 0" size="0.008 0.004" rgba="0.2 0.2 0.25 1"/>
    <body name="pole" pos="0 0 0">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="3.054168421e-4"/>
      <inertial pos="0 0 0.042" mass="0.055" diaginertia="9.398e-5 9.398e-5 1e-6"/>
      <geom name="rod" type="capsule" fromto="0 0 0 0 0 0.042" size="0.0015" rgba="0.8 0.8 0.85 1"/>
      <geom name="mass" type="cylinder" pos="0 0 0.042" euler="1.5708 0 0" size="0.008 0.003" rgba="0.85 0.3 0.2 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor" joint="hinge" gear="5.642105263e-3" ctrlrange="-3 3" ctrllimited="true"/>
  </actuator>
</mujoco>
