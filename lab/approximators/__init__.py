"""Approximators. Linear ones expose `features(x)`; θ lives in the algorithm's iterates."""

from lab.approximators.grid import Grid
from lab.approximators.interpolation import Interpolation
from lab.approximators.linear import LinearModel, QFunction, greedy, least_squares
from lab.approximators.llr import LocalLinearRegression
from lab.approximators.mlp import MLP
from lab.approximators.rbf import RBF
from lab.approximators.tabular import Tabular
from lab.approximators.tiles import TileCoding

GRID_BASES = {"tabular": Tabular, "interpolation": Interpolation, "rbf": RBF}

__all__ = ["Grid", "Interpolation", "LinearModel", "LocalLinearRegression", "MLP", "QFunction", "RBF",
           "Tabular", "TileCoding", "GRID_BASES", "greedy", "least_squares"]
