"""The wheeled inverted pendulum (issue 17's plant): its Lagrange model conserves energy without input, its
linearization is the source's, and LQR on it (Q = diag(8.7, 8.7, 1e-5, 1e-5), R = 4.8, continuous time, a 1 ms
integration step) balances the robot from six of the seven initial conditions of the study; from θ₀ = π/3 the
±5 N m limit lets it fall. (MuJoCo against the numpy model: test_plants.)"""

from dataclasses import replace

import numpy as np
import pytest

from lab.algorithms import lqr
from lab.systems import WheeledPendulum

STARTS = [(0, np.pi / 9), (0, 2 * np.pi / 9), (0.3, 0), (0.7, 0), (0.5, np.pi / 6), (0.5, np.pi / 4), (0, np.pi / 3)]


def energy(p: WheeledPendulum, x: np.ndarray) -> float:
    _, th, x_dot, th_dot = x
    m11, m12, m22 = p.base_mass + p.m_p, p.m_p * p.c * np.cos(th), p.J_p + p.m_p * p.c**2  # written out: a check
    return 0.5 * (m11 * x_dot**2 + 2 * m12 * x_dot * th_dot + m22 * th_dot**2) + p.m_p * p.g * p.c * np.cos(th)


def test_without_torque_the_energy_is_conserved_while_the_body_falls():
    p = WheeledPendulum()
    x = np.array([[0.0, 0.3, 0.0, 0.0]])
    e0 = energy(p, x[0])
    for _ in range(50):
        x = p.step(x, np.zeros((1, 1)))
    assert abs(x[0, 1]) > 2.5  # it fell over
    assert abs(energy(p, x[0]) - e0) < 1e-4 * abs(e0)


def test_the_parameters_and_the_linearization_are_the_sources():
    p = WheeledPendulum()
    assert p.J_w == 0.5 * 0.05**2 / 2 and p.J_p == 3.0 * (0.2**2 + 0.3**2) / 12 and p.base_mass == 1.5
    A, B = p.linearize()
    M0 = np.array([[4.5, 0.9], [0.9, 0.3025]])
    np.testing.assert_allclose(M0 @ A[2:, 1], [0, 3.0 * 9.81 * 0.3], atol=1e-12)
    np.testing.assert_allclose(M0 @ B[2:, 0], [2 / 0.05, 0], atol=1e-12)


def test_lqr_balances_from_six_of_the_seven_starts_and_the_torque_limit_drops_the_seventh():
    p = WheeledPendulum()
    A, B = p.linearize()
    K, _, _ = lqr.lqr(A, B, np.diag([8.7, 8.7, 1e-5, 1e-5]), np.array([[4.8]]))
    fine = replace(p, dt=0.001)  # continuous-time control: a 1 ms step, not a 10 ms hold
    caught = []
    for x0, th0 in STARTS:
        x = np.array([[x0, th0, 0.0, 0.0]])
        for _ in range(3000):
            x = fine.step(x, -x @ K.T)
        caught.append(bool(np.abs(x).max() < 0.03))
    assert caught == [True] * 6 + [False]


def study_problem(t_f: float = 2.0):
    from lab.algorithms import pontryagin

    p = WheeledPendulum()
    Q, R, S = np.diag([8.7, 8.7, 1e-5, 1e-5]), 4.8, np.diag([8.7, 8.7, 4.0, 3.0])
    K, P, _ = lqr.lqr(*p.linearize(), Q, np.array([[R]]))
    return pontryagin.OptimalProblem(p, Q, R, S, 5.0, t_f), K, P


@pytest.mark.slow
def test_the_optimal_trajectories_meet_pontryagins_conditions_and_beat_lqr_where_the_source_says():
    """From the seven starts, t_f = 2 s: every BVP solution meets the conditions (∂H/∂u = 0 where unsaturated, the
    state and costate equations to solve_bvp's 1e-6 and step by step between the samples, both boundary conditions);
    its cost is within 1 % of LQR's on starts 1-5, well below it on start 6 (17.2 vs 31.9 with u held over each 1 ms step: LQR saturates) and
    finite on start 7, where LQR falls (continuation from ½ x₀ finds it). The LQR costs are the same run to run."""
    from lab.algorithms import pontryagin

    problem, K, P = study_problem()
    lqr_costs, optimal = [], []
    for x0, th0 in STARTS:
        start = np.array([x0, th0, 0.0, 0.0])
        lqr_costs.append(pontryagin.closed_loop_cost(problem, lambda x: -x @ K.T, start)[0])
        traj = pontryagin.optimal_trajectory(problem, start, K, P)
        assert traj is not None, (x0, th0)
        r = pontryagin.optimality_residuals(problem, traj)
        assert r["stationarity"] < 1e-9 and r["dynamics"] <= 1e-6 and r["initial"] < 1e-12, r
        assert r["terminal"] < 1e-9 and r["flow"] < 1e-2, r  # (a relative defect of 1e-5 per 1 ms step)
        assert np.abs(traj.x[-1, :2]).max() < 0.05  # brought near upright at rest within t_f
        optimal.append(traj.cost)
    again = [pontryagin.closed_loop_cost(problem, lambda x: -x @ K.T, np.array([x0, th0, 0.0, 0.0]))[0]
             for x0, th0 in STARTS]
    assert again == lqr_costs
    for i in range(5):
        assert optimal[i] <= 1.01 * lqr_costs[i], (i, optimal[i], lqr_costs[i])
    assert optimal[5] < 0.6 * lqr_costs[5] and 17 < optimal[5] < 18
    assert lqr_costs[6] > 1e3 and 30 < optimal[6] < 36


@pytest.mark.slow
def test_optsf_learned_from_sixty_optimal_trajectories_matches_the_source_on_the_seven_starts():
    """60 BVP trajectories (t_f = 3 s) from starts uniform in ±(1 m, π/4, 1 m/s, 1 rad/s), an MLP of 20 ReLU units
    (121 weights) fitted to below 1e-3 held-out error; in closed loop (t_f = 2 s) its cost is within 1 % of LQR's
    on starts 1-5, far below it on 6, and it brings start 7 back, which LQR drops."""
    from lab.algorithms import optsf, pontryagin

    problem, K, P = study_problem(t_f=3.0)
    starts = np.random.default_rng(0).uniform(-1, 1, (60, 4)) * [1.0, np.pi / 4, 1.0, 1.0]
    data = optsf.optimal_dataset(problem, starts, K, P)
    assert data.failed == 0 and len(data.u) == 60 * 301
    p = problem.plant
    model, mse = optsf.fit_state_feedback(data, p.x_low, p.x_high)
    assert mse < 1e-3 and model.w.size == 121
    judged = pontryagin.OptimalProblem(p, problem.Q, problem.R, problem.S, problem.u_max, 2.0)
    for i, (x0, th0) in enumerate(STARTS):
        start = np.array([x0, th0, 0.0, 0.0])
        J_sf, _, x, _ = pontryagin.closed_loop_cost(judged, lambda s: model(s)[:, None], start)
        J_lqr = pontryagin.closed_loop_cost(judged, lambda s: -s @ K.T, start)[0]
        if i < 5:
            assert J_sf <= 1.01 * J_lqr, (i, J_sf, J_lqr)
        elif i == 5:
            assert J_sf < 0.6 * J_lqr
        else:
            assert J_lqr > 1e3 and J_sf < 40 and np.abs(x[-1, :2]).max() < 0.1
