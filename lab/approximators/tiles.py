"""Tile coding: T offset tilings of the state box, one active tile per tiling.

φ_i(x) = 1/T if tile i of some tiling holds x, else 0; so Σ_i φ_i(x) = 1 and a step size α on
φᵀθ moves Q̂(x) by α times the error, as with one table. Tiling t is shifted by
t · (1, 3, 5, …) / T tile widths (the asymmetric offsets of Sutton & Barto), so that the
tilings' boundaries do not line up along diagonals. Each tiling has one extra tile per axis to
cover the shift. Outside the box, x is clipped to it.

Source: R. S. Sutton, A. G. Barto, *Reinforcement Learning: An Introduction*, 2nd ed., 2018, Sec. 9.5.4.
"""

import numpy as np

from lab.approximators.local import LocalBasis


class TileCoding(LocalBasis):
    """Tile coding over the box: `tilings` offset tilings of `tiles` tiles per axis (see the module's formula)."""
    kind = "tiles"

    def __init__(self, low, high, tiles: tuple[int, ...], tilings: int = 8):
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        self.tiles = np.array(tiles, int)
        if self.tiles.shape != self.low.shape or self.tiles.min() < 1 or tilings < 1:
            raise ValueError(f"tile coding needs one tile count ≥ 1 per state axis ({self.low.size}) and ≥ 1 tilings, "
                             f"got {list(tiles)} and {tilings}")
        self.tilings = int(tilings)
        self.width = (self.high - self.low) / self.tiles
        d = self.low.size
        self.offsets = np.arange(self.tilings)[:, None] * (2 * np.arange(d) + 1)[None] / self.tilings % 1.0  # (T, d)
        self.per_tiling = int(np.prod(self.tiles + 1))
        self.n_features = self.tilings * self.per_tiling

    def weights(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices (N, T) of the active tile of each tiling, and their weights 1/T."""
        s = (np.clip(np.atleast_2d(x), self.low, self.high) - self.low) / self.width  # in tile widths
        idx = np.floor(s[:, None, :] + self.offsets[None]).astype(np.int64)  # (N, T, d), in [0, tiles]
        cols = np.ravel_multi_index(tuple(np.moveaxis(idx, 2, 0)), tuple(self.tiles + 1))
        cols = cols + np.arange(self.tilings)[None] * self.per_tiling
        return cols, np.full(cols.shape, 1.0 / self.tilings)
