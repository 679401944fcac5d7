"""Load a plant's MJCF, set and read its state by joint names, step it with the plant's sampling time."""

import mujoco
import numpy as np

from lab.package import ASSETS_DIR
from lab.systems.base import Plant
from lab.systems.integrators import wrap_angle


class MujocoPlant:
    """The plant's MJCF (lab/assets/mjcf/NAME.xml), driven through its `mujoco` Binding at the plant's dt."""

    def __init__(self, system: Plant, dt: float | None = None):
        if system.mujoco is None:
            raise ValueError(f"{system.name} has no MuJoCo model")
        self.name = system_name = system.name
        dt = system.dt if dt is None else dt
        self.binding = system.mujoco
        self.model = mujoco.MjModel.from_xml_path(str(ASSETS_DIR / "mjcf" / f"{system_name}.xml"))
        self.data = mujoco.MjData(self.model)
        self.substeps = max(1, int(round(dt / self.model.opt.timestep)))
        if not np.isclose(self.substeps * self.model.opt.timestep, dt):
            raise ValueError(f"{system_name}: sampling time {dt} is not a multiple of the MJCF timestep")

    def set_input_limits(self, low, high) -> None:
        """Give the actuators another range than the MJCF's (a stronger motor for a baseline controller)."""
        for i, act in enumerate(self.binding.actuators):
            self.model.actuator(act).ctrlrange[:] = (float(np.ravel(low)[i]), float(np.ravel(high)[i]))

    def set_state(self, x) -> None:
        """Put the model in state x (the plant's order mapped onto its joints) and recompute its kinematics."""
        b = self.binding
        x = b.to_joints(np.asarray(x, float).ravel())
        mujoco.mj_resetData(self.model, self.data)
        for i, joint in enumerate(b.positions):
            self.data.joint(joint).qpos[0] = x[i]
        for i, joint in enumerate(b.velocities):
            self.data.joint(joint).qvel[0] = x[len(b.positions) + i]
        mujoco.mj_forward(self.model, self.data)

    def state(self) -> np.ndarray:
        """The model's state in the plant's order, its angles wrapped to [-π, π)."""
        b = self.binding
        q = [wrap_angle(self.data.joint(j).qpos[0]) if j in b.angles else self.data.joint(j).qpos[0] for j in b.positions]
        v = [self.data.joint(j).qvel[0] for j in b.velocities]
        return b.from_joints(np.array(q + v, float))

    def step(self, u) -> np.ndarray:
        """Hold u for one sampling period and return the new state (MuJoCo's physics: for a plant whose MJCF only
        shows its states, `mujoco_steps = False`, this is not the lab's model)."""
        u = np.asarray(u, float).ravel()
        for i, act in enumerate(self.binding.actuators):
            self.data.actuator(act).ctrl[0] = u[i]
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        return self.state()

    @property
    def time(self) -> float:
        """MuJoCo's simulated time, in s."""
        return float(self.data.time)
