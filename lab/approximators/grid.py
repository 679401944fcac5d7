"""Rectangular grids of centers, shared by the grid-based bases."""

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True, eq=False)
class Grid:
    """Equidistant centers on the box [low, high] with `shape[d]` points along axis d.

    Centers are ordered like ``np.meshgrid(*axes, indexing="ij")`` raveled in C order,
    so that ``values.reshape(grid.shape)`` is an image with axis 0 = state 0.
    """

    low: np.ndarray
    high: np.ndarray
    shape: tuple[int, ...]

    def __post_init__(self):
        low, high = np.asarray(self.low, float), np.asarray(self.high, float)
        if low.shape != high.shape or low.ndim != 1 or len(self.shape) != low.size:
            raise ValueError(f"grid needs one size per state axis ({low.size}), got {list(self.shape)}")
        if min(self.shape) < 2:
            raise ValueError(f"grid needs at least 2 points per axis, got {list(self.shape)}")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "shape", tuple(int(n) for n in self.shape))

    @cached_property
    def axes(self) -> list[np.ndarray]:
        return [np.linspace(lo, hi, n) for lo, hi, n in zip(self.low, self.high, self.shape)]

    @cached_property
    def spacing(self) -> np.ndarray:
        return (self.high - self.low) / (np.array(self.shape) - 1)

    @cached_property
    def _last_cell(self) -> np.ndarray:
        return np.array(self.shape) - 2

    @property
    def size(self) -> int:
        """The number of grid points, the product of the shape."""
        return int(np.prod(self.shape))

    @cached_property
    def centers(self) -> np.ndarray:
        """All grid points, shape (size, d)."""
        mesh = np.meshgrid(*self.axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    def cell(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower-corner index (N, d) of the cell holding each clipped x, and the fraction t ∈ [0, 1] inside it."""
        s = (np.asarray(x).clip(self.low, self.high) - self.low) / self.spacing
        i = np.minimum(np.floor(s).astype(np.int64), self._last_cell)
        return i, s - i


class GridBasis:
    """A basis with one feature per grid point (its center)."""

    kind = ""

    def __init__(self, grid: Grid):
        self.grid = grid
        self.n_features = grid.size
        self.centers = grid.centers
