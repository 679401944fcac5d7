"""Linear-in-parameters approximation: Q̂(x, u_j) = φ(x)ᵀ θ[:, j], fitted by least squares."""

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp


class Basis(Protocol):
    """A linear basis: Q̂(x, u_j) = φ(x)ᵀ θ[:, j], φ(x) dense or sparse (N, n_features)."""

    kind: str  # its approximator.type (what lab/compiled's `basis_record` reads)
    n_features: int
    centers: np.ndarray | None  # the grid points of a grid basis (tabular, interpolation, RBF); None otherwise

    def features(self, x: np.ndarray):
        """φ(x), (rows, n_features), dense or sparse."""
        ...

    def q_rows(self, x: np.ndarray, thetas: np.ndarray) -> np.ndarray:
        """Row s of x under its own θ_s, [φ(x_s)ᵀ θ_s]_s, thetas stacked (S, n_features, m): several iterates'
        Q̂ in one batch (a run's snapshots rolled out together)."""
        ...


def least_squares(phi, y: np.ndarray, ridge: float = 0.0) -> np.ndarray:
    """θ = argmin ||Φ θ − y||² + ridge ||θ||², via the normal equations (dense, small n)."""
    phi = phi.toarray() if sp.issparse(phi) else np.asarray(phi)
    if ridge == 0.0:
        return np.linalg.lstsq(phi, y, rcond=None)[0]
    A = phi.T @ phi + ridge * np.eye(phi.shape[1])
    return np.linalg.solve(A, phi.T @ y)


@dataclass(frozen=True)
class LinearModel:
    """A fitted linear approximator f̂(x) = φ(x)ᵀ θ (for the function-approximation lesson)."""

    basis: Any  # a basis with `features(x)` and `q(x, θ)`
    theta: np.ndarray | None = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.basis.q(x, self.theta)

    def fit(self, x: np.ndarray, y: np.ndarray) -> "LinearModel":
        """The model refitted to (x, y) by least squares on this basis's features."""
        return LinearModel(self.basis, least_squares(self.basis.features(x), y))


@dataclass(frozen=True)
class QFunction:
    """Q̂(x, ·) = φ(x)ᵀ θ for a discrete action set; θ has shape (n_features, n_actions)."""

    basis: Any
    theta: np.ndarray
    actions: np.ndarray

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.basis.q(x, self.theta)

    def greedy(self, x: np.ndarray) -> np.ndarray:
        """h(x) = argmax_u Q̂(x, u); ties go to the first action in the list."""
        return greedy(self(x))

    def policy(self, x: np.ndarray) -> np.ndarray:
        """The greedy action at each row of x (the action itself, not its index)."""
        return self.actions[self.greedy(x)]



def greedy(q: np.ndarray) -> np.ndarray:
    """Index of the maximizing action per row; ties go to the lowest index."""
    return np.argmax(q, axis=1)
