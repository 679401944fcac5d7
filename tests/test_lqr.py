"""LQR and the Riccati iterations against python-control, scipy and closed forms."""

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import minimize_scalar

from lab.algorithms import lqr
from lab.algorithms.errors import NotStabilizing
from lab.systems.aircraft import Aircraft
from lab.systems.double_integrator import DoubleIntegrator
from lab.systems.scalar import Scalar


def test_dlqr_agrees_with_scipy_and_returns_python_controls_order():
    p = Aircraft()
    Q, R = np.eye(5), np.eye(2)
    K, S, E = lqr.dlqr(p.A, p.B, Q, R)
    X = scipy.linalg.solve_discrete_are(p.A, p.B, Q, R)
    np.testing.assert_allclose(S, X, rtol=1e-9)
    np.testing.assert_allclose(K, np.linalg.solve(R + p.B.T @ X @ p.B, p.B.T @ X @ p.A), rtol=1e-9)
    np.testing.assert_allclose(np.sort_complex(E), np.sort_complex(np.linalg.eigvals(p.A - p.B @ K)), atol=1e-10)
    assert max(abs(E)) < 1 < max(abs(np.linalg.eigvals(p.A)))  # stabilizes an unstable plant


def test_continuous_lqr_agrees_with_scipy():
    from lab.systems import Pendulum

    A, B = Pendulum().linearize()
    Q, R = np.diag([5.0, 0.1]), np.eye(1)
    K, S, _ = lqr.lqr(A, B, Q, R)
    np.testing.assert_allclose(S, scipy.linalg.solve_continuous_are(A, B, Q, R), rtol=1e-8)
    np.testing.assert_allclose(K, np.linalg.solve(R, B.T @ S), rtol=1e-8)


@pytest.mark.parametrize("gamma", [1.0, 0.95, 0.8])
def test_discounted_gain_is_bellman_consistent_by_simulation(gamma, rng):
    """Σ γᵗ (xᵀQx + uᵀRu) of u = −Kx from random x₀ equals x₀ᵀ P x₀."""
    p = Aircraft()
    Q, R = np.eye(5), np.eye(2)
    K, P, _ = lqr.discounted_dlqr(p.A, p.B, Q, R, gamma)
    np.testing.assert_allclose(lqr.riccati_operator(P, p.A, p.B, Q, R, gamma), P, rtol=1e-9)
    x = rng.normal(size=(20, 5))
    x0, total = x.copy(), np.zeros(20)
    for t in range(3000):
        u = -x @ K.T
        total += gamma**t * (np.einsum("ni,ij,nj->n", x, Q, x) + np.einsum("ni,ij,nj->n", u, R, u))
        x = p.step(x, u)
    np.testing.assert_allclose(total, np.einsum("ni,ij,nj->n", x0, P, x0), rtol=1e-8)


def test_scaling_only_a_is_not_the_discounted_solution():
    p, gamma = Scalar(), 0.8
    K, _, _ = lqr.discounted_dlqr(p.A, p.B, np.eye(1), np.eye(1), gamma)
    K_only_a, _, _ = lqr.dlqr(np.sqrt(gamma) * p.A, p.B, np.eye(1), np.eye(1))
    K_both, _, _ = lqr.dlqr(np.sqrt(gamma) * p.A, np.sqrt(gamma) * p.B, np.eye(1), np.eye(1))
    np.testing.assert_allclose(K_both, K, rtol=1e-10)
    assert abs(K_only_a[0, 0] - K[0, 0]) > 1e-3


@pytest.mark.parametrize("gamma", [0.3, 0.6, 0.9, 0.99])
def test_scalar_riccati_fixed_point_minimizes_the_closed_form_cost(gamma):
    p = Scalar()
    K, P, _ = lqr.discounted_dlqr(p.A, p.B, np.eye(1), np.eye(1), gamma)
    k_star = minimize_scalar(lambda k: float(p.cost_of_gain(k, gamma)), bounds=(0.0, 4.0), method="bounded",
                             options={"xatol": 1e-10}).x
    assert K[0, 0] == pytest.approx(k_star, abs=1e-5)
    assert float(p.cost_of_gain(K[0, 0], gamma)) == pytest.approx(P[0, 0], rel=1e-9)  # J(k*) = P x₀² with x₀ = 1
    a, b = p.a, p.b  # the reference's scalar forms
    Ps = P[0, 0]
    assert Ps == pytest.approx(1 + gamma * a**2 * Ps - gamma**2 * (a * b * Ps) ** 2 / (1 + gamma * b**2 * Ps), rel=1e-10)
    assert K[0, 0] == pytest.approx(gamma * a * b * Ps / (1 + gamma * b**2 * Ps), rel=1e-10)


def test_small_discount_makes_the_optimal_gain_destabilizing():
    """The lesson's threshold: the discounted-optimal k stops stabilizing where |a − b k| = 1."""
    p = Scalar()

    def closed_loop(gamma):
        K, _, _ = lqr.discounted_dlqr(p.A, p.B, np.eye(1), np.eye(1), gamma)
        return abs(p.a - p.b * K[0, 0])

    assert closed_loop(0.99) < 1 < closed_loop(0.2)  # the crossing is near γ = 0.28
    from scipy.optimize import brentq

    gamma_c = brentq(lambda g: closed_loop(g) - 1, 0.2, 0.99)
    assert 0.27 < gamma_c < 0.29
    assert closed_loop(gamma_c - 1e-3) > 1 > closed_loop(gamma_c + 1e-3)
    # and there J(k) is still finite: the discounted cost does not see the instability
    K, _, _ = lqr.discounted_dlqr(p.A, p.B, np.eye(1), np.eye(1), gamma_c - 1e-3)
    assert np.isfinite(p.cost_of_gain(K[0, 0], gamma_c - 1e-3))


def test_value_iteration_converges_to_the_dare_from_zero():
    p = Aircraft()
    Q, R = np.eye(5), np.eye(2)
    K_star, P_star, _ = lqr.dlqr(p.A, p.B, Q, R)
    for it in lqr.value_iteration(p.A, p.B, Q, R):
        if it.delta < 1e-11:
            break
    np.testing.assert_allclose(it.P, P_star, rtol=1e-8)
    np.testing.assert_allclose(it.K, K_star, rtol=1e-7)
    assert it.diagnostics["error"] < 1e-8


def test_policy_iteration_converges_monotonically_from_a_stabilizing_gain():
    p = DoubleIntegrator()
    Q, R = np.eye(2), np.eye(1)
    K_star, P_star, _ = lqr.dlqr(p.A, p.B, Q, R)
    K0 = np.array([[0.5, 1.0]])  # stabilizing: A − B K0 has spectral radius < 1
    iterates = []
    for it in lqr.policy_iteration(p.A, p.B, Q, R, K0):
        iterates.append(it)
        if it.delta < 1e-12 or it.k >= 30:
            break
    np.testing.assert_allclose(iterates[-1].P, P_star, rtol=1e-9)
    assert len(iterates) < 10  # quadratic convergence
    for a, b in zip(iterates, iterates[1:]):  # P_{j+1} ≤ P_j in the Loewner order
        assert np.linalg.eigvalsh(a.P - b.P).min() > -1e-9


def test_policy_iteration_refuses_a_non_stabilizing_start():
    p = Aircraft()
    with pytest.raises(NotStabilizing, match="needs a stabilizing K0: the spectral radius") as stop:
        next(lqr.policy_iteration(p.A, p.B, np.eye(5), np.eye(2), np.zeros((2, 5))))
    assert stop.value.quantity >= stop.value.threshold == 1.0
