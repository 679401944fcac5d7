"""Approximators. Linear ones expose `features(x)`; θ lives in the algorithm's iterates."""

from lab.approximators.grid import Grid
from lab.approximators.interpolation import Interpolation
from lab.approximators.linear import (
    Basis,
    LinearModel,
    QFunction,
    greedy,
    least_squares,
)
from lab.approximators.llr import LocalLinearRegression
from lab.approximators.mlp import MLP
from lab.approximators.rbf import RBF
from lab.approximators.tabular import Tabular
from lab.approximators.tiles import TileCoding

# The registries of approximator.type: linear bases (features(x), for Q-functions and least squares) and
# nonlinear regressors (fit(x, y), then f̂(x)), each built from the state box and the approximator's config.
BASES = {
    "tabular": lambda low, high, a: Tabular(Grid(low, high, tuple(a.grid))),
    "interpolation": lambda low, high, a: Interpolation(Grid(low, high, tuple(a.grid))),
    "rbf": lambda low, high, a: RBF(Grid(low, high, tuple(a.grid)), a.width, a.normalized),
    "tiles": lambda low, high, a: TileCoding(low, high, tuple(a.grid), a.tilings),
}
REGRESSORS = {
    "llr": lambda low, high, a, seed: LocalLinearRegression(low, high, a.k),
    "mlp": lambda low, high, a, seed: MLP(low, high, a.hidden, a.epochs, seed),
}

__all__ = ["BASES", "Basis", "Grid", "Interpolation", "LinearModel", "LocalLinearRegression", "MLP", "QFunction", "RBF",
           "REGRESSORS", "Tabular", "TileCoding", "greedy", "least_squares"]
