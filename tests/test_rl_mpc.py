"""RL + MPC on the oscillating masses (lab/algorithms/rl_mpc.py, lab/systems/oscillating_masses.py): the plant
against its MJCF and do-mpc's matrices, the one-step MPC against OSQP's answer, LSTD against the Lyapunov
equation's closed form, and the lesson's claim: with the horizon 1, the learned terminal value beats the nominal
terminal cost on the wrong model."""

import numpy as np
import pytest
import scipy.linalg

from lab.algorithms import mpc, rl_mpc
from lab.lessons import resolve
from lab.sim import MujocoPlant
from lab.systems import PLANTS
from lab.systems.linear import zero_order_hold
from lab.systems.oscillating_masses import TS, chain

LESSON = "oscillating-masses-rl-mpc"


@pytest.fixture(scope="module")
def plant():
    return PLANTS["oscillating_masses"]()


def test_the_mjcf_chain_is_do_mpcs_free_response_and_a_force_on_mass_2(plant):
    """MuJoCo's springs and masses, stepped 0.5 s: A x₀ to do-mpc's three digits, and a force on mass 2 moves it
    as the chain's zero-order hold does (the plant's B is do-mpc's instead: see its docstring)."""
    sim = MujocoPlant(plant)
    _, B_force = zero_order_hold(chain(1.0, 1.0), np.array([[0.0], [0.0], [0.0], [1.0]]), TS)
    A_exact = scipy.linalg.expm(chain(1.0, 1.0) * TS)
    for x0 in np.random.default_rng(0).uniform(-1, 1, (5, 4)):
        sim.set_state(x0)
        np.testing.assert_allclose(sim.state(), x0, atol=1e-12)  # (p₁, v₁, p₂, v₂) through the joints' order
        np.testing.assert_allclose(sim.step([0.0]), plant.A @ x0, atol=1e-3)
        sim.set_state(x0)
        np.testing.assert_allclose(sim.step([0.4]), A_exact @ x0 + 0.4 * B_force[:, 0], atol=1e-9)


def test_the_model_at_the_true_parameters_is_do_mpcs_and_a_wrong_one_differs(plant):
    A_hat, B_hat = plant.model(1.0, 1.0)
    np.testing.assert_allclose(A_hat, plant.A, atol=5e-4)
    np.testing.assert_allclose(B_hat, plant.B, atol=1e-12)
    A_bad, B_bad = plant.model(0.6, 1.4)
    assert np.abs(A_bad - plant.A).max() > 0.3 and np.abs(B_bad - plant.B).max() > 0.05


def test_the_one_step_mpc_is_the_qps_answer(plant):
    """The clipped vertex of R u² + (Ax + Bu)ᵀP(Ax + Bu) against OSQP on the horizon-1 QP (bounds active or not)."""
    rng = np.random.default_rng(1)
    M = rng.standard_normal((4, 4))
    P, R = M @ M.T + 0.1 * np.eye(4), 0.01
    A, B = plant.model(0.6, 1.4)
    qp = mpc.MPC(A, B, np.zeros((4, 4)), R * np.eye(1), 1, plant.u_low, plant.u_high, P=P)
    x = rng.uniform(-1, 1, (40, 4))
    u = rl_mpc.one_step_mpc(A, B, R, P, plant.u_low, plant.u_high)(x)
    np.testing.assert_allclose(u[:, 0], [qp.solve(row).u[0] for row in x], atol=1e-6)
    assert 0 < np.mean(np.abs(u) >= 0.5 - 1e-12) < 1  # both kinds of state were checked


def test_lstd_recovers_the_lyapunov_solution_of_a_quadratic_cost(plant):
    """On the closed loop x′ = Fx with the cost xᵀWx, the cost-to-go is xᵀPx with P = W + γFᵀPF: LSTD on the
    quadratic monomials and a constant finds P (and c = 0) from sampled transitions."""
    gamma, W = 0.95, np.diag([1.0, 0.5, 2.0, 0.1])
    F = plant.A - plant.B @ np.array([[0.3, 0.2, 0.5, 0.8]])
    x = np.random.default_rng(2).uniform(-1, 1, (500, 4))
    theta = rl_mpc.lstd_value(*rl_mpc.lstd_sums(x, x @ F.T, np.einsum("ti,ij,tj->t", x, W, x), gamma))
    P = scipy.linalg.solve_discrete_lyapunov(np.sqrt(gamma) * F.T, W)
    np.testing.assert_allclose(rl_mpc.terminal_weight(theta, 4), P, atol=1e-8)
    assert abs(theta[-1]) < 1e-8
    np.testing.assert_allclose(rl_mpc.value(theta, x), np.einsum("ti,ij,tj->t", x, P, x), atol=1e-8)


def test_the_sparse_reward_and_returns():
    x = np.array([[[0.05, 0.0, -0.09, 0.0], [0.2, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]])
    np.testing.assert_array_equal(rl_mpc.sparse_cost(x[0], 0.1), [0.0, 1.0, 0.0])
    assert rl_mpc.returns(x, 0.1)[0] == -1  # the last state ends the episode: not counted


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from lab.runs.runner import run_lesson

    lesson, out = resolve(LESSON), tmp_path_factory.mktemp("rl_mpc")
    first = run_lesson(lesson.id, lesson.experiment_config(), out / "a", show_progress=False).summary
    again = run_lesson(lesson.id, lesson.experiment_config(), out / "b", show_progress=False).summary
    return first, again


def test_with_horizon_one_the_learned_value_beats_the_nominal_terminal_cost_on_the_wrong_model(runs):
    summary, _ = runs
    block = summary["mpc"]
    rows = {r["controller"]: r for r in block["comparison"]}
    assert rows["RL + MPC N = 1"]["mean_return"] > rows["MPC N = 1, its model"]["mean_return"] + 10
    assert rows["MPC N = 10, true model"]["mean_return"] > rows["MPC N = 10, its model"]["mean_return"]
    for row in rows.values():  # the bounds hold: the QPs keep them, the one-step MPC clips to them
        assert row["constraint_violations"] == 0 and row["infeasible_steps"] == 0
        assert row["max_abs_u"] <= 0.5 + 1e-9 and row["cost"] > 0
    assert block["constraint_violations"] == 0 and block["horizon"] == 1
    assert block["model"] == {"stiffness": 2.0, "mass": 2.0}
    assert len(summary["history"]) == 10


def test_the_same_seed_gives_the_same_fits(runs):
    first, again = runs
    assert [h["greedy_return"] for h in first["history"]] == [h["greedy_return"] for h in again["history"]]
    assert first["mpc"]["comparison"] == again["mpc"]["comparison"]


def test_on_the_bad_model_rl_mpc_with_horizon_one_passes_nominal_mpc_with_horizon_ten_for_every_seed():
    """The source's headline on the lesson's default model: nominal N = 10 is poor there, and RL + MPC N = 1 with
    V_θ learned on the true plant reaches or passes it, at each of seeds 0–4 (measured −31.0 … −32.0 against
    −41.05); with the true model, nominal N = 10 is the better of the two (the good-model baseline)."""
    from lab.experiments import make_experiment

    lesson = resolve(LESSON)
    for seed in range(5):
        exp = make_experiment(lesson.experiment_config({"seed": seed, "rl_mpc.fidelity_points": 0}))
        its = list(exp.iterates())
        learned = exp.scores(exp.controller(its[-1]))[0]
        nominal = exp.baselines["MPC N = 10, its model"]["mean_return"]
        assert learned >= nominal + 5, (seed, learned, nominal)
        assert exp.baselines["MPC N = 10, true model"]["mean_return"] > learned


def test_the_combined_picture_runs_every_model_from_the_true_one_to_beyond_the_lessons(runs):
    summary, _ = runs
    rows = summary["mpc"]["fidelity"]
    assert [r["model_error"] for r in rows] == pytest.approx([0, 0.25, 0.5, 0.75, 1.0, 1.25])
    assert rows[0]["model_stiffness"] == rows[0]["model_mass"] == 1 and rows[4]["model_mass"] == 2
    comparison = {r["controller"]: r["mean_return"] for r in summary["mpc"]["comparison"]}
    assert rows[4]["RL + MPC N = 1"] == comparison["RL + MPC N = 1"]  # the lesson's own model: the run itself
    assert rows[4]["MPC N = 10, its model"] == comparison["MPC N = 10, its model"]
    assert rows[0]["MPC N = 10, its model"] == pytest.approx(comparison["MPC N = 10, true model"], abs=0.2)
    good, bad = rows[0], rows[4]
    assert good["MPC N = 10, its model"] > good["RL + MPC N = 1"]  # a good model: nominal N = 10 is better
    assert bad["RL + MPC N = 1"] > bad["MPC N = 10, its model"]  # a bad one: RL + MPC compensates
    learned = [r["RL + MPC N = 1"] for r in rows]
    assert all(b <= a + 0.5 for a, b in zip(learned, learned[1:]))  # RL + MPC degrades gently with the error
    assert all(r["MPC N = 1, its model"] <= -45 for r in rows)


def test_hindsight_relabeling_stores_each_transition_again_with_later_states_as_goals():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(2, 6, 4))  # two episodes of five transitions
    xs, xn, g, c = rl_mpc.hindsight(x, 3, 0.1, rng)
    assert len(xs) == len(xn) == len(g) == len(c) == 2 * 5 * 4
    rows = xs.reshape(2, 5, 4, 4)
    goals = g.reshape(2, 5, 4, 4)
    np.testing.assert_array_equal(rows[:, :, 0], x[:, :-1])  # the transition itself, first, with the goal 0
    np.testing.assert_array_equal(goals[:, :, 0], 0)
    for e in range(2):
        for t in range(5):
            for k in range(1, 4):
                later = [i for i in range(t + 1, 6) if np.array_equal(x[e, i], goals[e, t, k])]
                assert later, (e, t, k)  # a state the same episode reached after t
    np.testing.assert_array_equal(c, (np.abs(xs - g).max(axis=1) > 0.1).astype(float))
    np.testing.assert_array_equal(goals[:, 4, 1:], np.repeat(x[:, 5:6], 3, axis=1))  # the last: only x_T is later
    theta = np.zeros(8 * 9 // 2 + 1)
    assert rl_mpc.is_goal_conditioned(theta, 4) and rl_mpc.value(theta, x[0]).shape == (6,)


@pytest.mark.slow
def test_relabeling_helps_when_the_data_are_scarce():
    """The lesson's measurement: 10 episodes per fit, four hindsight goals per transition, mean over seeds 0–4
    rises from about −31.1 to −29.6."""
    from lab.experiments import make_experiment

    lesson = resolve(LESSON)

    def mean_return(relabel: int) -> float:
        finals = []
        for seed in range(5):
            exp = make_experiment(lesson.experiment_config({"seed": seed, "rl_mpc.episodes": 10, "rl_mpc.relabel": relabel,
                                                            "rl_mpc.fidelity_points": 0}))
            finals.append(exp.scores(exp.controller(list(exp.iterates())[-1]))[0])
        return float(np.mean(finals))

    without, with_goals = mean_return(0), mean_return(4)
    assert without == pytest.approx(-31.1, abs=0.3) and with_goals == pytest.approx(-29.6, abs=0.3)
