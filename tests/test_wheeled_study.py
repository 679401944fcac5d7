"""The wheeled pendulum's study as `lab run` writes it: the cost table of LQR, optSF and NFQ from the seven
conditions (issue 17's Table 1), what the lesson says of the zero-order hold, and the parts in params.npz and the
recording. One headless run of the lesson for the module (optSF's 100 trajectories, NFQ's 200 episodes)."""

import numpy as np
import pytest

from lab.algorithms import pontryagin
from lab.compute.executor import ExecutorJobs
from lab.experiments.wheeled import CONDITIONS, WheeledStudyExperiment
from lab.lessons import resolve
from lab.runs.recording import read_recording
from lab.runs.runner import run_lesson

pytestmark = pytest.mark.slow
LESSON = "wheeled-pendulum-lqr-optsf-nfq"


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheeled")
    lesson = resolve(LESSON)
    config = lesson.experiment_config()
    jobs = ExecutorJobs()  # as `lab run` does: optSF's trajectories over one worker per core
    try:
        result = run_lesson(LESSON, config, out, show_progress=False, source=tuple(lesson.source), jobs=jobs)
    finally:
        jobs.close()
    return result.summary, out, config


def test_the_cost_table_has_the_seven_conditions_and_the_three_controllers(study):
    summary, _, _ = study
    table = summary["cost_table"]
    assert [(r["x0"], r["theta0"]) for r in table] == [(x, pytest.approx(th)) for x, th in CONDITIONS]
    assert all(set(r) == {"x0", "theta0", "J_lqr", "J_optsf", "J_nfq"} for r in table)
    assert CONDITIONS[5] == (0.5, pytest.approx(np.pi / 4)) and CONDITIONS[6] == (0.0, pytest.approx(np.pi / 3))


def test_lqr_balances_six_conditions_reproducibly_and_condition_seven_is_not_stabilized(study):
    """LQR's costs with t_f = 2 s, its feedback evaluated continuously, are the source's Table 1 (1.047, 7.329,
    0.578, 3.122, 7.644, 30.916) within 0.01, the same when computed again, and the ±5 N m limit lets the body fall
    from θ₀ = π/3 (the source's "—")."""
    summary, _, config = study
    J = [r["J_lqr"] for r in summary["cost_table"]]
    assert J[6] is None and all(j is not None for j in J[:6])
    np.testing.assert_allclose(J[:6], [1.047, 7.329, 0.578, 3.122, 7.644, 30.916], atol=0.01)
    again = [r["J_lqr"] for r in WheeledStudyExperiment(config).cost_table(None)]
    assert again[6] is None and again[:6] == pytest.approx(J[:6], rel=0.01)


def test_optsf_is_no_worse_than_lqr_on_one_to_five_better_on_six_and_stabilizes_seven(study):
    summary, _, _ = study
    table = summary["cost_table"]
    for r in table[:5]:
        assert r["J_optsf"] <= 1.01 * r["J_lqr"], r
    assert table[5]["J_optsf"] < 0.6 * table[5]["J_lqr"]  # 17.2 against 31.9: LQR saturates, optSF planned for it
    assert table[6]["J_optsf"] is not None and table[6]["J_optsf"] < 60
    o = summary["optsf"]
    assert o["trajectories"] == 100 and o["failed"] == 0 and o["weights"] == 121 and o["validation_mse"] < 1e-3
    assert o["samples"] == 100 * 301  # every 10 ms of t_f = 3 s


def test_nfq_with_the_lessons_seed_stabilizes_conditions_three_and_four(study):
    summary, _, _ = study
    table = summary["cost_table"]
    assert table[2]["J_nfq"] is not None and table[3]["J_nfq"] is not None, [r["J_nfq"] for r in table]
    for r in table:  # discrete actions held 10 ms: never cheaper than the continuous optimum
        if r["J_nfq"] is not None:
            assert r["J_nfq"] >= 0.99 * r["J_optsf"]
    history = summary["history"]
    assert len(history) == 200 and history[-1]["selected"] % 10 == 0


def test_a_ten_millisecond_hold_makes_lqr_drop_condition_six(study):
    """What the lesson says of the zero-order hold: held 10 ms, LQR still balances 1-5 at nearly the same cost,
    but from condition 6 the body falls (continuous time: 30.9)."""
    _, _, config = study
    exp = WheeledStudyExperiment(config)
    policy, _ = exp.controller_policy("LQR")
    starts = np.array([(x0, th0, 0.0, 0.0) for x0, th0 in CONDITIONS[:6]])
    held = exp.closed_loops("LQR", policy, 0.01, starts)
    continuous = exp.closed_loops("LQR", policy, 0.0, starts)
    for h, c in zip(held[:5], continuous[:5], strict=True):
        assert h.stabilized and c.stabilized and abs(h.cost - c.cost) < 0.03 * c.cost
    assert continuous[5].stabilized and not held[5].stabilized and held[5].cost > 100 * continuous[5].cost


def test_params_and_the_recording_hold_the_three_controllers(study):
    summary, out, _ = study
    with np.load(out / "params.npz") as p:
        assert p["lqr_gain"].shape == (1, 4) and p["optsf_weights"].size == 121
        assert p["theta"].size == 5 * 20 + 20 + 20 * 20 + 20 + 20 + 1 and list(p["layers"]) == [5, 20, 20, 1]
        np.testing.assert_allclose(summary["lqr_gain"], p["lqr_gain"].ravel())
    docs = read_recording(out / "run.rrd")
    assert any("cost_table" in path for path in docs)


def test_the_bvp_closed_loop_and_the_table_use_the_same_cost():
    """J of the table = pontryagin's cost on the closed loop's samples over [0, t_f] (the BVP's own J)."""
    exp = WheeledStudyExperiment(resolve(LESSON).experiment_config())
    policy, _ = exp.controller_policy("LQR")
    loop = exp.closed_loops("LQR", policy, 1e-3, np.array([[0.3, 0.0, 0.0, 0.0]]))[0]
    problem = exp.optimal_problem(2.0)
    w = loop.t <= 2.0 + 1e-9
    assert loop.cost == pytest.approx(problem.cost(loop.t[w], loop.x[w], loop.u[w]))
    assert loop.cost == pytest.approx(pontryagin.closed_loop_cost(problem, policy, loop.x0)[0])


def test_each_millisecond_of_hold_costs_condition_six_about_one(study):
    """The lesson's source-table note: the feedback held over each 1 ms step (comparison.feedback_hold_ms = 1)
    instead of evaluated continuously adds about 1.0 to J₆ per millisecond; conditions 1–5 move by under 1 %."""
    _, _, config = study
    exp = WheeledStudyExperiment(config)
    policy, hold = exp.controller_policy("LQR")
    assert hold == 0.0  # the lesson's default: continuous
    starts = np.array([(x0, th0, 0.0, 0.0) for x0, th0 in CONDITIONS[:6]])
    J = {ms: [loop.cost for loop in exp.closed_loops("LQR", policy, ms / 1e3, starts)] for ms in (0, 1, 2)}
    assert J[1][5] - J[0][5] == pytest.approx(1.0, abs=0.1) and J[2][5] - J[1][5] == pytest.approx(1.2, abs=0.2)
    for c, h in zip(J[0][:5], J[1][:5], strict=True):
        assert abs(h - c) < 0.01 * c


def test_the_source_block_holds_table_one_and_says_where_the_lab_differs(study):
    summary, _, _ = study
    rows = {r["quantity"].split(" for ")[0] + (" 7" if "condition 7" in r["quantity"] else ""): r
            for r in summary["source"]}
    lqr, optsf, seven, nfq = (rows["Table 1, J_LQR"], rows["Table 1, J_optSF"], rows["Table 1, J_optSF 7"],
                              rows["Table 1, J_NFQ"])
    assert lqr["agrees"] and lqr["one_sided"] == [] and lqr["difference"] < 0.01  # "—" on both sides for 7
    assert optsf["agrees"] and optsf["difference"] < 0.15
    assert seven["agrees"] and 42 < seven["lab"] < 44.886  # caught by the unconstrained plans, as the source's
    assert nfq["tolerance"] is None and nfq["agrees"] is None and "Not reproduced" in nfq["note"]
    assert all(r["setting_differs"] == [] for r in summary["source"])


def test_with_the_input_limit_inside_the_bvp_optsf_catches_condition_seven_cheaper(study):
    """The option the lesson keeps beside the source's: trajectories planned with |u| ≤ ū (Pontryagin's minimum
    principle) make a feedback that catches condition 7 for about 40, against about 43 for the source's plans."""
    summary, _, config = study
    limited = config.model_copy(update={"comparison": config.comparison.model_copy(update={"bvp_input_limit": True})})
    exp = WheeledStudyExperiment(limited)
    policy, hold = exp.controller_policy("optSF")
    loop = exp.closed_loops("optSF", policy, hold, np.array([[0.0, np.pi / 3, 0.0, 0.0]]))[0]
    assert loop.stabilized and 38 < loop.cost < summary["cost_table"][6]["J_optsf"] - 1


def test_nfqs_curves_over_seeds_are_each_seeds_own_learning_and_their_summary(study):
    """The lab's Fig. 6 (comparison.curve_seeds): one learner per seed, the same episodes as the lesson's own run
    with that seed; summary.json's `nfq_curves` gives the mean cost and the failures per episode."""
    from lab.experiments.wheeled import curve_summary

    summary, _, config = study
    short = config.model_copy(update={"comparison": config.comparison.model_copy(update={"curve_seeds": 2}),
                                      "algorithm": config.algorithm.model_copy(update={"max_iter": 10})})
    exp = WheeledStudyExperiment(short)
    assert exp.nfq_curves(compute=False) is None or exp.nfq_curves(compute=False)["cost"].shape == (2, 10)
    curves = exp.nfq_curves()
    assert curves["cost"].shape == curves["failed"].shape == (2, 10)
    own = summary["history"][:10]  # seed 1, the lesson's: its first ten episodes
    np.testing.assert_allclose(curves["cost"][0], [h["episode_cost"] for h in own])
    np.testing.assert_array_equal(curves["failed"][0], [h["failed"] for h in own])
    assert exp.nfq_curves(compute=False) is not None  # kept on disk
    block = curve_summary(curves, [1, 2])
    assert block["seeds"] == [1, 2] and len(block["mean_cost"]) == 10
    assert block["failed"] == curves["failed"].sum(axis=0).tolist()
    assert block["mean_cost"][0] == pytest.approx(curves["cost"][:, 0].mean())
