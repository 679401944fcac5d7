"""Bases whose features are local: each x has a few non-zero φ_i(x), given by `weights(x) -> (cols, w)`."""

import numpy as np
import scipy.sparse as sp


class LocalBasis:
    """A basis with a few active features at each x (interpolation, tile coding): `weights` gives their columns and
    values, from which the features, Q̂ and the online learners' updates are gathered without a dense φ."""
    n_features: int
    centers: np.ndarray | None = None  # a grid basis's centers; None for a basis without (tile coding)

    def weights(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The active features of each row of x: their columns and their values, two (rows, active) arrays."""
        raise NotImplementedError

    def features(self, x: np.ndarray) -> sp.csr_matrix:
        """φ(x) as a CSR matrix (N, n_features) with the same number of entries in every row."""
        cols, w = self.weights(x)
        n, c = cols.shape
        return sp.csr_matrix((w.ravel(), cols.ravel(), np.arange(0, n * c + 1, c)), shape=(n, self.n_features))

    def q(self, x: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """φ(x)ᵀθ by gathering the active rows of θ (no sparse matrix)."""
        cols, w = self.weights(x)
        return np.einsum("nc,nc...->n...", w, theta[cols])

    def q_rows(self, x: np.ndarray, thetas: np.ndarray) -> np.ndarray:
        """Row s under its own θ_s (thetas stacked, (S, n_features, m)): the same gather and sum as `q`."""
        cols, w = self.weights(x)
        return np.einsum("nc,nc...->n...", w, thetas[np.arange(len(cols))[:, None], cols])

    def weights_one(self, x) -> tuple:
        """`weights` of one state (bases with a faster plain-Python path override it)."""
        cols, w = self.weights(np.asarray(x, float)[None])
        return cols[0], w[0]
