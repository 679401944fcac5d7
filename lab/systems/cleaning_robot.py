"""Cleaning robot on a corridor of six cells.

Description
-----------
A robot moves left or right along six cells. At the left end (x = 0) it can
recharge (reward 1); at the right end (x = 5) it finds trash to collect
(reward 5). Both ends are terminal: once there the robot stays, and every later
reward is 0.

State
-----
| index | name | unit | bounds |
|-------|------|------|--------|
| 0     | `x`  | cell | {0, 1, 2, 3, 4, 5}; 0 and 5 terminal |

Input
-----
| index | name | unit | bounds |
|-------|------|------|--------|
| 0     | `u`  | cell | {−1 (left), +1 (right)} |

Rewards
-------
`lecture`: 1 for moving into x = 0, 5 for moving into x = 5, 0 otherwise.

Parameters
----------
None; the lecture's discount is γ = 0.5.

References
----------
L. Buşoniu et al., *Reinforcement Learning and Dynamic Programming Using Function
Approximators*, CRC Press, 2010, Example 2.1; Delft RL lecture notes.
"""

from dataclasses import dataclass

import numpy as np

from lab.systems.base import Drawing, Plant, Shape


@dataclass(frozen=True)
class CleaningRobot(Plant):
    n_cells: int = 6
    dt: float = 1.0

    name = "cleaning_robot"
    state_names = ("x",)
    state_units = ("cell",)
    input_names = ("u",)
    input_units = ("cell",)
    rewards = ("lecture",)
    recording_eye = ((2.5, -5.5, 3.5), (2.5, 0.0, 0.0))  # above the row of cells, in front

    def drawing(self, x: np.ndarray) -> Drawing:
        """The row of cells, and the robot moving from cell to cell above them."""
        pos = np.stack([x[:, 0], np.zeros(len(x)), np.zeros(len(x))], axis=1)
        mins = [[i - 0.5, -0.5, 0.0] for i in range(self.n_cells)]
        return Drawing("robot", (Shape("cells", "boxes", (mins, [[1.0, 1.0, 0.01]] * self.n_cells)),
                                 Shape("robot/body", "points", ([[0.0, 0.0, 0.2]],), 0.25)),
                       self.recording_eye, pos + [0.0, 0.0, 0.5], 0.03, translations=pos)

    @property
    def x_low(self) -> np.ndarray:
        return np.array([0.0])

    @property
    def x_high(self) -> np.ndarray:
        return np.array([self.n_cells - 1.0])

    @property
    def u_low(self) -> np.ndarray:
        return np.array([-1.0])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([1.0])

    @property
    def states(self) -> np.ndarray:
        """All states, shape (6, 1)."""
        return np.arange(self.n_cells, dtype=float)[:, None]

    def terminal(self, x: np.ndarray) -> np.ndarray:
        return (x[:, 0] == 0) | (x[:, 0] == self.n_cells - 1)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x' = x + u in the interior; terminal states are absorbing."""
        moved = np.clip(x + np.sign(u), 0, self.n_cells - 1)
        return np.where(self.terminal(x)[:, None], x, moved)

    def reward(self, kind: str = "lecture", q=(), r=1.0):
        if kind != "lecture":
            raise ValueError(f"cleaning_robot has no reward {kind!r}; allowed: {list(self.rewards)}")
        last = self.n_cells - 1

        def rho(x: np.ndarray, u: np.ndarray, x_next: np.ndarray) -> np.ndarray:
            live = ~self.terminal(x)
            return live * (1.0 * (x_next[:, 0] == 0) + 5.0 * (x_next[:, 0] == last))

        return rho
