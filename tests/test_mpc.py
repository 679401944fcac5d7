"""Linear MPC (lab/algorithms/mpc.py) on the double integrator of the course's MPC part: A = [[1, 1], [0, 1]],
B = [1, 0.5]ᵀ, stage cost xᵀx + u², |u| ≤ 1, |x|∞ ≤ 5. Closed forms and what the theory promises: the LQR input
where no constraint binds, constraints kept where the QP is feasible, the short horizon's failure and the terminal
cost's cure, the fictitious LQR tail, the terminal set, and warm starting."""

import numpy as np
import pytest

from lab.algorithms import lqr, mpc

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[1.0], [0.5]])
Q, R = np.eye(2), np.eye(1)
U, X = np.array([1.0]), np.array([5.0, 5.0])


def step(x, u):
    return x @ A.T + u @ B.T


def controller(N: int, terminal: bool = True, **kw) -> mpc.MPC:
    P = lqr.dlqr(A, B, Q, R)[1] if terminal else None
    return mpc.MPC(A, B, Q, R, N, -U, U, P=P, x_low=-X, x_high=X, **kw)


def settled(loop: mpc.ClosedLoop) -> bool:
    return bool(loop.feasible.all() and np.isfinite(loop.x[-1]).all() and np.abs(loop.x[-1]).max() < 1e-3)


@pytest.mark.parametrize("N", [1, 5, 10, 20])
def test_with_no_constraint_active_the_first_input_is_lqrs(N):
    """With the DARE's P as terminal weight the tail beyond N costs exactly x_Nᵀ P x_N: u₀* = −Kx̂ (python-control's
    K), for any N, while no bound is reached."""
    K = lqr.dlqr(A, B, Q, R)[0]
    c = controller(N)
    for x0 in ([0.3, -0.2], [-0.1, 0.25], [0.5, 0.0]):
        sol = c.solve(np.array(x0))
        assert sol.feasible and np.abs(sol.u_pred).max() < 1
        np.testing.assert_allclose(sol.u, -K @ np.array(x0), atol=1e-6)


@pytest.mark.parametrize("r", [1.0, 0.1])
def test_mpc_keeps_the_constraints_where_it_is_feasible_and_clipped_lqr_does_not(r):
    """From a grid of starts: wherever MPC's QP stays feasible its closed loop never leaves |u| ≤ 1, |x|∞ ≤ 5. The
    LQR gain clipped to |u| ≤ 1 leaves the state box from some of those same starts once R = 0.1 (it brakes late:
    from (−5, 3.5) it reaches x = 6.4); with R = 1 it happens to brake in time from all of them."""
    K = lqr.dlqr(A, B, Q, r * R)[0]
    starts = [np.array([p, v]) for p in np.linspace(-5, 5, 11) for v in np.linspace(-4, 4, 17)]
    mpc_violations, lqr_violations, feasible_runs = 0, 0, 0
    for x0 in starts:
        loop = mpc.closed_loop(mpc.MPC(A, B, Q, r * R, 10, -U, U, P=lqr.dlqr(A, B, Q, r * R)[1], x_low=-X,
                                       x_high=X), step, x0, 30)
        if not loop.feasible.all():
            continue
        feasible_runs += 1
        mpc_violations += mpc.violations(loop.x, loop.u, -X, X, -U, U)
        x, us, xs = x0.copy(), [], [x0.copy()]
        for _ in range(30):
            u = np.clip(-K @ x, -U, U)
            x = A @ x + B @ u
            us.append(u)
            xs.append(x)
        lqr_violations += mpc.violations(np.array(xs), np.array(us), -X, X, -U, U) > 0
    assert feasible_runs >= 100 and mpc_violations == 0
    assert (lqr_violations >= 2) if r < 1 else (lqr_violations == 0), lqr_violations


def test_a_short_horizon_without_terminal_cost_goes_infeasible_and_the_lqr_terminal_cost_converges():
    """From x₀ = (−4, 3.5), rushing towards the wall at +5: a 30-step QP is feasible (the start can be stopped in
    time), but MPC with N = 2 and no terminal cost does not brake early enough and its QP becomes infeasible a few
    steps later; with the LQR terminal cost the same N brakes in time and converges."""
    x0 = np.array([-4.0, 3.5])
    assert controller(30).solve(x0).feasible
    bare = mpc.closed_loop(controller(2, terminal=False), step, x0, 40)
    assert not bare.feasible.all()
    assert settled(mpc.closed_loop(controller(2), step, x0, 40))


def test_the_fictitious_lqr_tail_follows_the_gain_after_nc_steps():
    K = lqr.dlqr(A, B, Q, R)[0]
    c = controller(10, K=K, N_c=3)
    sol = c.solve(np.array([-3.0, 1.0]))
    assert sol.feasible
    for k in range(3, 10):
        np.testing.assert_allclose(sol.u_pred[k], -K @ sol.x_pred[k], atol=1e-6)


def test_a_terminal_set_holds_the_last_predicted_state():
    box = np.array([0.05, 0.05])
    sol = controller(10, terminal_box=box).solve(np.array([-3.0, 1.0]))
    assert sol.feasible and np.all(np.abs(sol.x_pred[-1]) <= box + 1e-6)
    far = controller(2, terminal_box=box).solve(np.array([-3.0, 1.0]))
    assert not far.feasible  # two steps of |u| ≤ 1 cannot reach the box


def test_warm_starting_cuts_osqp_iterations():
    x0 = np.array([-4.5, 2.0])
    warm = mpc.closed_loop(controller(20), step, x0, 40)
    cold = mpc.closed_loop(controller(20, warm=False), step, x0, 40)
    np.testing.assert_allclose(warm.x, cold.x, atol=1e-6)
    assert cold.iterations.sum() > 1.1 * warm.iterations.sum(), (cold.iterations.sum(), warm.iterations.sum())


def test_the_lesson_writes_the_mpc_block_and_its_comparison(tmp_path):
    from lab.lessons import resolve
    from lab.runs.runner import run_lesson

    lesson = "double-integrator-mpc-vs-lqr"
    short = run_lesson(lesson, resolve(lesson).experiment_config({"mpc.horizon": 2, "mpc.terminal": "none"}),
                       tmp_path / "short", show_progress=False).summary["mpc"]
    assert short["infeasible_steps"] > 0 and short["horizon"] == 2 and short["terminal"] == "none"
    full = run_lesson(lesson, resolve(lesson).experiment_config(), tmp_path / "lqr", show_progress=False).summary
    m = full["mpc"]
    assert m["infeasible_steps"] == 0 and m["constraint_violations"] == 0 and m["max_abs_u"] <= 1 + 1e-6
    assert [row["controller"] for row in m["comparison"]] == ["MPC", "clipped LQR"]
    assert m["cost"] <= m["comparison"][1]["cost"] + 1e-6  # MPC optimizes the cost the clipped gain only follows
    assert np.abs(m["final_state"]).max() < 1e-3 and full["iterations"] <= 30
    wide = run_lesson(lesson, resolve(lesson).experiment_config({"reward.r": 0.1, "evaluation.initial_state": [-5.0, 3.5]}),
                      tmp_path / "r01", show_progress=False).summary["mpc"]
    assert wide["constraint_violations"] == 0 and wide["comparison"][1]["constraint_violations"] > 0
