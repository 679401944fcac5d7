"""The acrobot's classical baseline as an experiment: energy-based swing-up with an LQR catch (Spong).

The plant is the learners' own (Sutton & Barto's acrobot, 5 Hz, the same integrator) with one
difference, the motor: |τ| ≤ swing_up.max_torque instead of 1 N m. The rollout is judged like
the learned policies' (return under the lesson's reward design, time above the line), plus when
the LQR takes over for good.
"""

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from lab.algorithms import energy_swing_up
from lab.algorithms.energy_swing_up import EnergySwingUp
from lab.algorithms.evaluation import Rollout
from lab.algorithms.iterate import Iterate
from lab.common.colors import image_of, to_uint8, viridis
from lab.experiments import viewer
from lab.experiments.base import Experiment, Slice, record_map_axes, slice_grid
from lab.experiments.lqr import record_matrices

BALANCED_TOL = 1e-3  # |x − x_up|∞ at the end of the rollout, rad and rad/s


@dataclass(eq=False)
class SwingUpExperiment(Experiment):
    layout = viewer.row(
        viewer.rollout("swing-up and catch"),
        viewer.column(viewer.picture("/surfaces/energy", "E − E_top on the slice"),
                      viewer.picture("/surfaces/policy", "controller τ(x)"), viewer.text("/surfaces/legend", "legend")),
        viewer.column(viewer.tensor("/lqr/K", "catching LQR gain K"),
                      viewer.picture("/lqr/eigenvalues", "eigenvalues of A − BK")))

    @cached_property
    def system(self):
        return replace(super().system, max_torque=self.config.swing_up.max_torque)

    @property
    def gains(self) -> dict[str, float]:
        s = self.config.swing_up
        return {"k_p": s.k_p, "k_d": s.k_d, "k_e": s.k_e, "catch": s.catch}

    def done(self, it: Iterate) -> bool:
        return True

    def controller(self, it: Iterate) -> EnergySwingUp:
        return EnergySwingUp(self.system, it.K, it.P, **self.gains)

    # -- what the page and the recording draw --------------------------------------------
    def energy_and_torque(self, it: Iterate, cut: Slice | None = None) -> tuple[np.ndarray, np.ndarray]:
        """E − E_top and the controller's τ on a 2-D slice, as (41, 41) arrays."""
        grid, points = slice_grid(self.system, cut or self.default_slice)
        energy = self.system.energy(points) - self.system.upright_energy
        return energy.reshape(grid.shape), self.controller(it)(points)[:, 0].reshape(grid.shape)

    def record_iterate(self, rec, it: Iterate) -> None:
        A, B = energy_swing_up.sampled_linearization(self.system)
        record_matrices(rec, it.k, it.P, it.K, np.linalg.eigvals(A - B @ it.K))

    def record_snapshot(self, rec, it: Iterate) -> None:
        energy, tau = self.energy_and_torque(it)
        span, tau_max = float(np.abs(energy).max()) or 1.0, self.system.max_torque
        rec.image("surfaces/energy", it.k, to_uint8(viridis(image_of(energy), -span, span)))  # centred on E_top
        rec.image("surfaces/policy", it.k, to_uint8(viridis(image_of(tau), -tau_max, tau_max)))
        rec.tensor("surfaces/energy/values", it.k, image_of(energy), ["state 1", "state 0"])
        rec.tensor("surfaces/policy/values", it.k, image_of(tau), ["state 1", "state 0"])
        record_map_axes(rec, self.system, energy.shape, self.default_slice.axes, ("surfaces/energy", "surfaces/policy"))
        span = float(np.abs(energy).max())
        rec.document("surfaces/legend", it.k, f"**E − E_top** (J): viridis, dark violet = {-span:.4g}, yellow = {span:.4g}\n\n"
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
        return {**self.system.summary_of(rollout.t, rollout.x),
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
