"""Multilinear interpolation on an N-D grid: the pyramidal ("fuzzy") basis.

φ_i(x) = ∏_d max(0, 1 − |x_d − c_{i,d}| / Δ_d),  with Σ_i φ_i(x) = 1 and φ_i(c_j) = δ_ij.

Each x has at most 2^d non-zero features, so features are a scipy.sparse CSR matrix.
Outside the box, x is clipped to it. Source: Buşoniu et al. (2010), Sec. 4.2 (fuzzy Q-iteration).
"""

from itertools import product

import numpy as np

from lab.approximators.grid import Grid, GridBasis
from lab.approximators.local import LocalBasis


class Interpolation(GridBasis, LocalBasis):
    """Multilinear interpolation on a grid (the fuzzy partition of triangular memberships): the 2^d corners of the cell
    that holds x, each weighted by the product of its 1-D hat functions, so that the features sum to 1."""
    kind = "interpolation"

    def __init__(self, grid: Grid):
        super().__init__(grid)
        d = len(grid.shape)
        self._corners = np.array(list(product((0, 1), repeat=d)))  # (2^d, d)
        strides = [int(np.prod(grid.shape[k + 1:])) for k in range(d)]
        self._axes = [(float(lo), float(hi), float(h), int(n), st)
                      for lo, hi, h, n, st in zip(grid.low, grid.high, grid.spacing, grid.shape, strides)]
        self._strides = np.array(strides)
        self._corner_offsets = self._corners @ self._strides  # (2^d,) the corners' flat offsets from the lower one
        self._corner_list = [(int(o), tuple(int(c) for c in corner))
                             for o, corner in zip(self._corner_offsets, self._corners)]

    def weights(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices (N, 2^d) of the corners of the cell holding each x, and their weights φ."""
        base, t = self.cells(x)
        return base[:, None] + self.corner_offsets, self.corner_weights(t)

    def cells(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The C-order flat index (N,) of the lower corner of the cell holding each clipped x, and the fractions
        t (N, d) of x inside that cell."""
        i, t = self.grid.cell(np.atleast_2d(x))
        return i @ self._strides, t

    def corner_weights(self, t: np.ndarray) -> np.ndarray:
        """φ of the 2^d corners (N, 2^d) at fractions t: ∏_d (t_d if the corner is upper along d else 1 − t_d),
        the product taken over d in order, one axis at a time (no (N, 2^d, d) temporary)."""
        w = np.ones((len(t), 1))
        for t_d in t.T:
            w = (w[:, :, None] * np.stack([1.0 - t_d, t_d], axis=1)[:, None, :]).reshape(len(t), -1)
        return w

    @property
    def corner_offsets(self) -> np.ndarray:
        """The corners' flat offsets (2^d,) from the lower one, in the order of `weights`' columns."""
        return self._corner_offsets

    def weights_one(self, x) -> tuple:
        """`weights` of one state in plain Python (the online learners' inner loop)."""
        base, frac = 0, []
        for xd, (lo, hi, h, n, stride) in zip(x, self._axes):
            s = (min(max(float(xd), lo), hi) - lo) / h
            i = min(int(s), n - 2)
            base += i * stride
            frac.append(s - i)
        cols, w = [], []
        for offset, corner in self._corner_list:
            weight = 1.0
            for c, t in zip(corner, frac):
                weight *= t if c else 1.0 - t
            cols.append(base + offset)
            w.append(weight)
        return cols, w
