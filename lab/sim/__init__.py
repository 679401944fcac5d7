"""MuJoCo side: the simulator shown in the page (lab/assets/mjcf/<plant>.xml, bound by the plant's `mujoco`)."""

from lab.sim.plant import MujocoPlant

__all__ = ["MujocoPlant"]
