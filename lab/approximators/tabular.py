"""Tabular ("crisp") basis: one indicator per grid point, x mapped to its nearest point.

On a discrete state space whose states are the grid points (the cleaning robot),
this is the exact lookup table of classical Q-iteration.
"""

import numpy as np
import scipy.sparse as sp

from lab.approximators.grid import GridBasis


class Tabular(GridBasis):
    """A table: one feature per grid point, the one nearest to x (x clipped to the grid's box)."""
    kind = "tabular"

    def index(self, x: np.ndarray) -> np.ndarray:
        """The flat index of the grid point nearest to each row of x."""
        s = np.rint((np.clip(np.atleast_2d(x), self.grid.low, self.grid.high) - self.grid.low) / self.grid.spacing)
        return np.ravel_multi_index(tuple(s.astype(np.int64).T), self.grid.shape)

    def features(self, x: np.ndarray) -> sp.csr_matrix:
        """φ(x) as a CSR matrix with one 1 per row, at its grid point."""
        cols = self.index(x)
        n = cols.size
        return sp.csr_matrix((np.ones(n), cols, np.arange(n + 1)), shape=(n, self.n_features))

    def q(self, x: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Q̂(x, ·): the table's rows at the grid points of x."""
        return theta[self.index(x)]

    def q_rows(self, x: np.ndarray, thetas) -> np.ndarray:
        """Row s of x under its own θ_s (see Basis.q_rows): each row's table entry."""
        return thetas[np.arange(len(x)), self.index(x)]
