"""The functions a code task may ask a student to write: the signature, what of the lab's it replaces (a
`pluggable` function, lab/algorithms/plugins.py), the reference with the student's signature, and fixed cases.

`replacement(plugin, call)` is the lab's function with the student's (`call`, the sandbox) inside: the lab's
algorithm then runs unchanged, with every sweep going through the student's code.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from lab.algorithms import lqr, q_iteration, td_control


class WrongAnswer(Exception):
    """The student's function answered with the wrong shape or a non-finite value."""


@dataclass(frozen=True)
class Plugin:
    name: str
    params: tuple[str, ...]
    replaces: Callable  # the lab's pluggable function
    reference: Callable  # the lab's answer, with the student's signature
    adapt: Callable[[Callable], Callable]  # the student's function → one with the replaced function's signature
    cases: Callable[[], list[tuple[str, tuple]]]


def _checked(name: str, value: np.ndarray, shape: tuple) -> np.ndarray:
    if value.shape != shape:
        raise WrongAnswer(f"{name} returned an array of shape {value.shape}, expected {shape}")
    if not np.all(np.isfinite(value)):
        raise WrongAnswer(f"{name} returned a non-finite value")
    return value


def _backup_reference(theta, phi_next, R, gamma):
    return q_iteration.bellman_backup_t.reference(theta.T, phi_next, R.T, gamma).T


def _backup_adapt(student: Callable) -> Callable:
    transposed: dict[int, np.ndarray] = {}  # R_t → R, the same object each sweep (the sandbox keeps it)

    def bellman_backup_t(theta_t, phi_next, R_t, gamma):
        R = transposed.setdefault(id(R_t), np.ascontiguousarray(R_t.T))
        return np.ascontiguousarray(_checked("bellman_backup", student(theta_t.T, phi_next, R, gamma), R.shape).T)
    return bellman_backup_t


def _backup_cases() -> list[tuple[str, tuple]]:
    rng = np.random.default_rng(0)
    out = []
    for n, m, gamma, what in [(12, 3, 0.9, "12 states, 3 actions, γ = 0.9"), (30, 5, 0.98, "30 states, 5 actions"),
                              (7, 1, 0.0, "one action, γ = 0"), (20, 4, 0.5, "θ = 0")]:
        weights = sp.random(m * n, n, density=0.3, random_state=rng, format="csr") + sp.eye(m * n, n, format="csr")
        weights = sp.csr_matrix(weights.multiply(1 / weights.sum(axis=1)))  # rows of interpolation weights
        theta = np.zeros((n, m)) if what == "θ = 0" else rng.normal(size=(n, m))
        out.append((what, (theta, weights, rng.normal(size=(n, m)), gamma)))
    return out


def _riccati_adapt(student: Callable) -> Callable:
    def riccati_operator(P, A, B, Q, R, gamma):
        return _checked("riccati_step", student(P, A, B, Q, R, gamma), P.shape)
    return riccati_operator


def _riccati_cases() -> list[tuple[str, tuple]]:
    rng = np.random.default_rng(1)
    out = [("scalar, P = 0", (np.zeros((1, 1)), np.array([[1.1]]), np.array([[1.0]]), np.eye(1), np.eye(1), 1.0))]
    for n, m, gamma, what in [(3, 1, 1.0, "3 states, 1 input"), (5, 2, 0.9, "5 states, 2 inputs, γ = 0.9"),
                              (4, 4, 0.5, "4 states, 4 inputs, γ = 0.5")]:
        M = rng.normal(size=(n, n))
        out.append((what, (M @ M.T, rng.normal(size=(n, n)), rng.normal(size=(n, m)), np.eye(n) * 2.0,
                           np.eye(m) * 0.5, gamma)))
    return out


def _td_adapt(student: Callable) -> Callable:
    def q_learning_step(q, u, r, q_next, gamma, alpha):
        return float(_checked("q_learning_step", np.asarray(student(q, u, r, q_next, gamma, alpha)), ()))
    return q_learning_step


def _td_cases() -> list[tuple[str, tuple]]:
    rng = np.random.default_rng(2)
    out = [("a zero TD error", (np.array([1.0, 2.0, 3.0]), 2, 0.5, np.array([2.5, 0.0, 1.0]), 1.0, 0.1))]
    for m, what in [(3, "3 actions"), (5, "5 actions, a negative reward"), (1, "one action")]:
        q, q_next = rng.normal(size=m), rng.normal(size=m)
        out.append((what, (q, int(rng.integers(m)), float(rng.normal()), q_next, 0.95, 0.3)))
    return out


PLUGINS = {p.name: p for p in [
    Plugin("bellman_backup", ("theta", "phi_next", "R", "gamma"), q_iteration.bellman_backup_t, _backup_reference,
           _backup_adapt, _backup_cases),
    Plugin("riccati_step", ("P", "A", "B", "Q", "R", "gamma"), lqr.riccati_operator,
           lqr.riccati_operator.reference, _riccati_adapt, _riccati_cases),  # type: ignore[attr-defined]
    Plugin("q_learning_step", ("q", "u", "r", "q_next", "gamma", "alpha"), td_control.q_learning_step,
           td_control.q_learning_step.reference, _td_adapt, _td_cases),  # type: ignore[attr-defined]
]}
