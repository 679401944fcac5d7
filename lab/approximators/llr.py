"""Local linear regression: a non-parametric approximator.

f̂(x) = [x, 1]ᵀ β(x),  β(x) = argmin_β Σ_{i ∈ kNN(x)} ([x_i, 1]ᵀ β − y_i)²,
the k nearest samples found in the box-normalized input space.
Source: Buşoniu, lecture notes Part II; Atkeson, Moore & Schaal (1997), "Locally weighted learning".
"""

import numpy as np
from scipy.spatial import cKDTree


class LocalLinearRegression:
    """Local linear regression: f̂(x) is the least-squares plane through the k samples nearest to x (in the box scaled
    to the unit cube), fitted when asked."""
    kind = "llr"
    theta = None  # a nonlinear regressor has no linear weights θ (the lesson shows its values)

    def __init__(self, low: np.ndarray, high: np.ndarray, k: int = 5):
        self.low, self.high, self.k = np.asarray(low, float), np.asarray(high, float), int(k)

    def _scale(self, x: np.ndarray) -> np.ndarray:
        return (x - self.low) / (self.high - self.low)

    def fit(self, x: np.ndarray, y: np.ndarray) -> "LocalLinearRegression":
        """Keep the samples and index them for nearest-neighbour queries (at least k of them)."""
        if len(x) < self.k:
            raise ValueError(f"local linear regression needs at least k={self.k} samples, got {len(x)}")
        self.x, self.y = np.asarray(x, float), np.asarray(y, float)
        self.tree = cKDTree(self._scale(self.x))
        return self

    def __call__(self, x: np.ndarray) -> np.ndarray:
        _, nn = self.tree.query(self._scale(np.atleast_2d(x)), k=self.k)
        xs = self._scale(self.x[nn])  # (N, k, d)
        design = np.concatenate([xs, np.ones(xs.shape[:2] + (1,))], axis=2)
        beta = np.linalg.pinv(design) @ self.y[nn][..., None]  # (N, d+1, 1), a batched least squares
        query = np.append(self._scale(np.atleast_2d(x)), 1.0 * np.ones((len(nn), 1)), axis=1)
        return np.einsum("nd,nd->n", query, beta[..., 0])
