"""The acrobot's classical baseline as an experiment: energy-based swing-up with an LQR catch (Spong).

The plant is the learners' own (Sutton & Barto's acrobot, 5 Hz, the same integrator) with one
difference, the motor: |τ| ≤ swing_up.max_torque instead of 1 N m. The rollout is judged like
the learned policies' (return under the lesson's reward design, time above the line), plus when
the LQR takes over for good.
"""

from collections.abc import Iterator
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from lab.algorithms import energy_swing_up
from lab.algorithms.energy_swing_up import EnergySwingUp
from lab.algorithms.iterate import Iterate
from lab.config import ExperimentConfig
from lab.evaluation import GoalRegion, Rollout, evaluate, goal_region
from lab.experiment import Slice, above_the_line, record_map_axes, slice_grid
from lab.systems import SYSTEMS

BALANCED_TOL = 1e-3  # |x − x_up|∞ at the end of the rollout, rad and rad/s


@dataclass(eq=False)
class SwingUpExperiment:
    config: ExperimentConfig
    is_control = True
    layout = "swing_up"

    @cached_property
    def system(self):
        return replace(SYSTEMS[self.config.system](), max_torque=self.config.swing_up.max_torque)

    @cached_property
    def reward(self):
        r = self.config.reward
        return self.system.reward(r.type, q=r.q, r=r.r)

    @property
    def gains(self) -> dict[str, float]:
        s = self.config.swing_up
        return {"k_p": s.k_p, "k_d": s.k_d, "k_e": s.k_e, "catch": s.catch}

    def iterates(self) -> Iterator[Iterate]:
        s = self.config.swing_up
        return energy_swing_up.run(self.system, np.diag(s.q), s.r * np.eye(1), **self.gains)

    def done(self, it: Iterate) -> bool:
        return True

    def controller(self, it: Iterate) -> EnergySwingUp:
        return EnergySwingUp(self.system, it.K, it.P, **self.gains)

    @cached_property
    def goal(self) -> GoalRegion:
        e = self.config.evaluation
        return goal_region(self.system, e.goal_center, e.goal_radius)

    def evaluate_iterate(self, it: Iterate, x0=None) -> Rollout:
        e = self.config.evaluation
        x0 = e.initial_state if x0 is None else x0
        return evaluate(self.system, self.controller(it), self.reward, x0, e.duration_s,
                        self.config.gamma, self.goal, e.hold_s)

    # -- what the page and the recording draw --------------------------------------------
    @property
    def default_slice(self) -> Slice:
        return Slice(tuple(self.system.roa_axes), tuple(float(v) for v in self.system.upright))

    def energy_and_torque(self, it: Iterate, cut: Slice | None = None) -> tuple[np.ndarray, np.ndarray]:
        """E − E_top and the controller's τ on a 2-D slice, as (41, 41) arrays."""
        grid, points = slice_grid(self.system, cut or self.default_slice)
        energy = self.system.energy(points) - self.system.upright_energy
        return energy.reshape(grid.shape), self.controller(it)(points)[:, 0].reshape(grid.shape)

    def record_iterate(self, rec, it: Iterate) -> None:
        A, B = energy_swing_up.sampled_linearization(self.system)
        rec.log_matrices(it.k, it.P, it.K, np.linalg.eigvals(A - B @ it.K))

    def record_snapshot(self, rec, it: Iterate) -> None:
        energy, tau = self.energy_and_torque(it)
        rec.log_energy_and_torque(it.k, energy, tau, self.system.max_torque)
        record_map_axes(rec, self.system, energy.shape, self.default_slice.axes, ("surfaces/energy", "surfaces/policy"))
        span = float(np.abs(energy).max())
        rec.log_legend(it.k, f"**E − E_top** (J): viridis, dark violet = {-span:.4g}, yellow = {span:.4g}\n\n"
                             f"**τ(x)** (N m): viridis, dark violet = {-self.system.max_torque:g}, "
                             f"yellow = {self.system.max_torque:g}")

    def record_final(self, rec, it: Iterate, rollout: Rollout | None = None) -> dict:
        """`above_the_line` as for the learned policies, and `swing_up`: when the LQR takes over for good and
        whether the acrobot ends balanced."""
        if rollout is None:
            return {}
        pi = self.controller(it)
        catching = pi.catching(rollout.x[:-1])
        rec.log_signal("rollout/signals/lqr_acting", rollout.t[:-1], catching.astype(float))
        caught_at = None
        if catching[-1]:
            released = np.flatnonzero(~catching)
            caught_at = float(rollout.t[released[-1] + 1] if released.size else rollout.t[0])
        end = pi.deviation(rollout.x[-1])
        return {"above_the_line": above_the_line(self.system, rollout),
                "swing_up": {"max_torque": self.system.max_torque, **self.gains, "K": it.K.tolist(),
                             "caught_at_s": caught_at, "lqr_share": float(catching.mean()),
                             "balanced": bool(caught_at is not None and np.abs(end).max() <= BALANCED_TOL),
                             "max_abs_torque": float(np.abs(rollout.u).max())}}

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        out = {"gains": np.array(list(self.gains.values())),  # k_p, k_d, k_e, catch
               "max_torque": np.array(self.system.max_torque)}
        if it is not None:
            out.update(K=it.K, P=it.P)
        return out
