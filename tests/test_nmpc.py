"""Nonlinear MPC on the DC-motor pendulum (lab/algorithms/nmpc.py): CasADi's model is the plant's, the terminal
LQR is the DARE of its linearization and NMPC's first input near the top is that LQR's, warm starting saves IPOPT
iterations, and the lesson's claim: 0.5 s of horizon swings the pendulum up with the LQR terminal cost and not
without it."""

import numpy as np
import pytest
import scipy.linalg

from lab.algorithms import lqr
from lab.experiments import make_experiment
from lab.lessons import resolve
from lab.systems.linear import zero_order_hold

pytest.importorskip("casadi")
LESSON = "pendulum-nmpc-swing-up"


def experiment(**overrides):
    return make_experiment(resolve(LESSON).experiment_config({f"nmpc.{k}": v for k, v in overrides.items()}))


def test_casadis_model_is_the_plants_over_a_control_period():
    e = experiment()
    controller, p = e.controller(), e.system
    for x0, u in (([-3.0, 1.0], 2.5), ([0.4, -5.0], -3.0), ([2.0, 10.0], 0.7)):
        x = np.array([x0])
        for _ in range(e.hold):
            x = p.step(x, np.array([[u]]))
        F = np.array(controller.F(np.array(x0), u)).ravel()
        F[0] = (F[0] + np.pi) % (2 * np.pi) - np.pi
        np.testing.assert_allclose(F, x[0], atol=2e-6)  # RK4 at 10 ms against the plant's RK4 at 5 ms


def test_the_terminal_weight_is_the_dare_of_the_zero_order_hold_linearization():
    e = experiment()
    controller = e.controller()
    A, B = e.system.linearize()
    A_d, B_d = zero_order_hold(A, B, controller.period)
    A_f, B_f = controller.linearization()
    np.testing.assert_allclose(A_f, A_d, rtol=1e-5)  # RK4 of 10 ms: error O(h⁵) per step
    np.testing.assert_allclose(B_f, B_d, rtol=1e-5)
    P = scipy.linalg.solve_discrete_are(A_f, B_f, controller.period * controller.Q, controller.period * controller.R)
    np.testing.assert_allclose(controller.P, P, rtol=1e-9)


def test_near_the_top_the_first_input_is_the_terminal_lqrs():
    e = experiment()
    controller = e.controller()
    A_f, B_f = controller.linearization()
    K = lqr.dlqr(A_f, B_f, controller.period * controller.Q, controller.period * controller.R)[0]
    for x0 in ([1e-3, 0.0], [0.0, 2e-3], [-1e-3, 1e-3]):
        controller.plan = None
        u = controller.solve(np.array(x0)).u
        np.testing.assert_allclose(u, -K @ np.array(x0), rtol=2e-3, atol=1e-9)


def test_warm_starting_saves_ipopt_iterations():
    e = experiment(terminal="lqr")

    def iterations(warm: bool) -> int:
        controller, x, total = e.controller(), np.asarray(e.config.evaluation.initial_state, float), 0
        for _ in range(30):
            if not warm:
                controller.plan = None
            sol = controller.solve(x)
            total += sol.iterations
            for _ in range(e.hold):
                x = e.system.step(x[None], sol.u[None])[0]
        return total

    assert iterations(True) < 0.8 * iterations(False)


def run(tmp_path, **overrides):
    from lab.runs.runner import run_lesson

    lesson = resolve(LESSON)
    config = lesson.experiment_config({f"nmpc.{k}": v for k, v in overrides.items()})
    return run_lesson(lesson.id, config, tmp_path / "_".join(map(str, overrides.values())), show_progress=False).summary


def test_half_a_second_of_horizon_swings_up_with_the_lqr_terminal_cost_and_not_without(tmp_path):
    with_lqr = run(tmp_path, terminal="lqr")["mpc"]
    without = run(tmp_path, terminal="none")["mpc"]
    assert with_lqr["time_up_s"] is not None and with_lqr["time_up_s"] < 1.5
    assert with_lqr["stays_up_from_s"] == with_lqr["time_up_s"] and np.abs(with_lqr["final_state"]).max() < 1e-3
    assert without["time_up_s"] is None  # 0.5 s sees no way up: it swings but never gets there
    for block in (with_lqr, without):
        assert block["max_abs_u"] <= 3.0 + 1e-9 and block["constraint_violations"] == 0
        assert block["infeasible_steps"] == 0
    longer = run(tmp_path, terminal="none", horizon=20)["mpc"]
    assert longer["time_up_s"] is not None  # a 1-s horizon finds the swing without the terminal cost


def test_a_period_off_the_plants_sampling_is_refused():
    with pytest.raises(ValueError, match="nmpc.period: must be a multiple of pendulum's sampling time"):
        resolve(LESSON).experiment_config({"nmpc.period": 0.013})


def test_without_casadi_the_run_stops_with_the_install_line(monkeypatch):
    import sys

    from lab.algorithms.errors import MissingExtra

    e = experiment()  # the lesson loads and validates without CasADi: only the run needs it
    monkeypatch.setitem(sys.modules, "casadi", None)  # `import casadi` now raises ImportError
    iterates = e.receding_horizon()
    with pytest.raises(MissingExtra, match=r"pip install -e '\.\[nmpc\]'"):
        next(iterates)
