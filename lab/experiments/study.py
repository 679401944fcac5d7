"""The curse-of-dimensionality study: grids measured on the plants the lab can grid, computed for one it cannot,
and the LQR solution that needs no grid (lab/algorithms/grid_cost.py)."""

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from lab.algorithms import grid_cost
from lab.algorithms.iterate import Iterate
from lab.experiments import viewer
from lab.experiments.base import Experiment
from lab.systems import PLANTS
from lab.systems.linear import zero_order_hold

MEASURED = ("pendulum", "cartpole", "acrobot")  # 2, 4 and 4 states


@dataclass(eq=False)
class StudyExperiment(Experiment):
    layout = viewer.row(
        viewer.column(viewer.series("/diagnostics/sweep_ms", "ms per sweep, per row of the study"),
                      viewer.series("/diagnostics/memory_mb", "MiB of Φ′, per row of the study")),
        viewer.text("/study/row", "the row (timeline: row of the study)"))

    def rows(self) -> Iterator[Iterate]:
        """The study's rows as iterates (the registry's run for grid_cost)."""
        cfg, plant = self.config, self.system
        m = len(plant.input_names)
        A_c, B_c = plant.linearize(plant.upright, np.zeros(m))[:2]
        A, B = zero_order_hold(A_c, B_c, plant.dt)
        Q, R = np.diag(cfg.reward.q), cfg.reward.r * np.eye(m)
        return grid_cost.run({name: PLANTS[name]() for name in MEASURED}, cfg.study.points_per_axis,
                             cfg.study.max_points, (cfg.system, plant), (A, B, Q, R, cfg.gamma))

    def done(self, it: Iterate) -> bool:
        return it.k >= self.config.algorithm.max_iter  # else every row of the study: the generator ends it

    def record_iterate(self, rec, it: Iterate) -> None:
        d = it.diagnostics
        how = "measured" if d["measured"] else "computed from the measured rate"
        rec.document("study/row", it.k, f"**{it.label}**: {d['points']:.4g} points × {d['actions']} actions, "
                                            f"{d['memory_mb']:.4g} MiB, {d['sweep_ms']:.4g} ms per sweep ({how})")

    def record_final(self, rec, it: Iterate, rollout=None) -> dict:
        return {}
