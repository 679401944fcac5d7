"""Normalized Gaussian radial basis functions on a grid of centers.

φ_i(x) = exp(−Σ_d (x_d − c_{i,d})² / σ_d²) / Σ_j exp(−Σ_d (x_d − c_{j,d})² / σ_d²),
σ_d = width · Δ_d (Δ_d the grid spacing). Normalized RBFs sum to 1 at every x; with normalized=False the
features are the plain Gaussians (the numerator), as the notes' Rosenbrock example has them.
Source: Buşoniu et al. (2010), Sec. 3.3 and the LSPI pendulum example, Sec. 5.6.
"""

import numpy as np

from lab.approximators.grid import Grid, GridBasis


class RBF(GridBasis):
    """Gaussian RBFs, one per grid point, normalized by default (see the module's formula)."""
    kind = "rbf"

    def __init__(self, grid: Grid, width: float = 1.0, normalized: bool = True):
        super().__init__(grid)
        self.width, self.normalized = float(width), bool(normalized)
        self.sigma = self.width * grid.spacing
        self._all_columns = np.arange(self.n_features)

    def features(self, x: np.ndarray) -> np.ndarray:
        """φ(x), (rows, n_features): the separable Gaussians' outer product per row, normalized to sum to 1 (their
        limit, the nearest centre's feature, where they all underflow)."""
        x = np.atleast_2d(x)
        # Gaussians are separable: build the product over axes as an outer product per row.
        phi = np.ones((x.shape[0], 1))
        for d, c in enumerate(self.grid.axes):
            g = np.exp(-(((x[:, d : d + 1] - c[None, :]) / self.sigma[d]) ** 2))
            phi = (phi[:, :, None] * g[:, None, :]).reshape(x.shape[0], -1)
        if not self.normalized:
            return phi
        total = phi.sum(axis=1, keepdims=True)
        far = total[:, 0] == 0.0  # every Gaussian underflowed: the normalized features' limit, the nearest center
        if far.any():
            phi[far], total[far] = self._nearest(x[far]), 1.0
        return phi / total

    def _nearest(self, x: np.ndarray) -> np.ndarray:
        """The limit of the normalized features far from every center, (rows, n_features): 1 at the nearest center
        (along each axis the nearest, as the Gaussians are separable), 0 elsewhere."""
        index = np.ravel_multi_index([np.abs(x[:, d : d + 1] - c[None, :]).argmin(axis=1)
                                      for d, c in enumerate(self.grid.axes)], self.grid.shape)
        out = np.zeros((len(x), self.n_features))
        out[np.arange(len(x)), index] = 1.0
        return out

    def q(self, x: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Q̂(x, ·) = φ(x)ᵀθ, (rows, m)."""
        return self.features(x) @ theta

    def q_rows(self, x: np.ndarray, thetas) -> np.ndarray:
        """Row s of x under its own θ_s (see Basis.q_rows): the features once, then one product per row."""
        phi = self.features(x)
        return np.concatenate([phi[s : s + 1] @ theta for s, theta in enumerate(thetas)])

    def features_one(self, x) -> np.ndarray:
        """φ(x) of one state, (n_features,): the separable product as a flat outer product."""
        phi = np.ones(1)
        for xd, c, s in zip(x, self.grid.axes, self.sigma):
            phi = np.multiply.outer(phi, np.exp(-(((xd - c) / s) ** 2))).ravel()
        if not self.normalized:
            return phi
        total = phi.sum()
        return phi / total if total > 0.0 else self._nearest(np.asarray(x, float)[None])[0]

    def weights_one(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Every feature is active: (all columns, φ(x)), so that the online learners treat RBFs like a local basis."""
        return self._all_columns, self.features_one(x)
