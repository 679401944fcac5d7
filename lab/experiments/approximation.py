"""The function-approximation experiment: several approximators fitted to one target function, compared."""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lab.algorithms.iterate import Iterate
from lab.approximators import BASES, REGRESSORS, LinearModel
from lab.common.colors import image_of, to_uint8, viridis
from lab.experiments.base import Experiment


@dataclass(eq=False)
class ApproximationExperiment(Experiment):
    validation_shape = (31, 31)

    def models(self) -> dict:
        """algorithm.compare's approximators, each a maker of an unfitted model (linear bases by least squares)."""
        cfg, s = self.config, self.system
        a = cfg.approximator

        def maker(kind: str):
            if kind in REGRESSORS:
                return lambda: REGRESSORS[kind](s.x_low, s.x_high, a, cfg.seed)
            return lambda: LinearModel(BASES[kind](s.x_low, s.x_high, a))

        return {kind: maker(kind) for kind in cfg.algorithm.compare}

    def training_points(self, rng: np.random.Generator) -> np.ndarray:
        s = self.system
        return rng.uniform(s.x_low, s.x_high, size=(self.config.samples, len(s.x_low)))

    def other_draws(self, rng: np.random.Generator) -> list[np.ndarray]:
        """The training sets after the first, for the spread over algorithm.draws random draws."""
        return [self.training_points(rng) for _ in range(self.config.algorithm.draws - 1)]

    @cached_property
    def validation_points(self) -> np.ndarray:
        return self.system.validation_grid(self.validation_shape[0])

    def record_iterate(self, rec, it: Iterate) -> None:
        """One approximator's fitted surface on the validation grid, with its validation error."""
        rec.picture(f"approximation/{it.label}", to_uint8(viridis(image_of(it.values.reshape(self.validation_shape)))))
        rec.document(f"approximation/{it.label}/mse", None, f"validation MSE = {it.delta:.6g}")

    def record_final(self, rec, it: Iterate, rollout=None) -> dict:
        return {}

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        out = {} if it is None or it.theta is None else {"theta": it.theta}
        out["validation_points"] = self.validation_points
        return out
