"""A plant whose input is held for several sampling periods: a slower control period over the same physics."""

import numpy as np


class Held:
    """`system` with each input held for `steps` of its samples: dt = steps · system.dt.

    Everything else (bounds, names, rewards, MuJoCo binding) is the wrapped plant's.
    """

    def __init__(self, system, steps: int):
        self.system, self.steps = system, int(steps)
        self.dt = system.dt * self.steps

    def __getattr__(self, name):
        return getattr(self.system, name)

    @property
    def held(self) -> tuple:
        """(the wrapped plant, the steps of it per input)."""
        return self.system, self.steps

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        for _ in range(self.steps):
            x = self.system.step(x, u)
        return x

    def step_one(self, x, u: float) -> tuple[float, float]:
        for _ in range(self.steps):
            x = self.system.step_one(x, u)
        return x
