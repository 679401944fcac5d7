"""MuJoCo side: the simulator shown in the page (assets/mjcf/<system>.xml)."""

from lab.sim.plant import BINDINGS, MujocoPlant

__all__ = ["BINDINGS", "MujocoPlant"]
