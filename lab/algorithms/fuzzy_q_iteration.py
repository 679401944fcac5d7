"""Fuzzy Q-iteration: Q-iteration with the pyramidal (multilinear interpolation) basis.

    θ_{ℓ+1}[i, j] = ρ(x_i, u_j) + γ max_{j'} Σ_{i'} φ_{i'}(f(x_i, u_j)) θ_ℓ[i', j']

x_i are the grid centers (the cores of the triangular membership functions). The
mapping is a γ-contraction in the ∞-norm, so ||θ_ℓ − θ*||∞ ≤ γ^ℓ ||θ_0 − θ*||∞.
Source: Buşoniu, Ernst, De Schutter, Babuška, "Approximate dynamic programming with a
fuzzy parameterization", Automatica 46(5), 2010; Buşoniu et al. (2010), Alg. 4.3.
"""

from collections.abc import Iterator

from lab.algorithms import q_iteration
from lab.algorithms.iterate import Iterate
from lab.algorithms.problem import Problem
from lab.approximators import Interpolation


def run(problem: Problem, basis: Interpolation, theta0=None, tol: float = 0.0,
        compiled: bool | None = None) -> Iterator[Iterate]:
    """`q_iteration.run` on the interpolation basis (its compiled sweeps where they pay; see there)."""
    if not isinstance(basis, Interpolation):
        raise ValueError("fuzzy Q-iteration needs approximator.type = 'interpolation'")
    yield from q_iteration.run(problem, basis, theta0, tol, compiled)
