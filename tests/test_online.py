"""Online Q-learning and SARSA on the pendulum: the learner swings up, its Q̂ moves towards fuzzy Q-iteration's,
SARSA improves its episodes, the same seed gives the same learning curve, and the fast paths equal the batched ones."""

from itertools import islice

import numpy as np
import pytest

from lab.approximators import Grid, Interpolation, TileCoding
from lab.experiments import QExperiment
from lab.lessons import resolve
from lab.runs.recording import read_recording
from lab.runs.runner import run_lesson
from lab.spec.config import ConfigError
from lab.systems import Pendulum

QL = resolve("pendulum-q-learning")


def iterates(lesson, n: int, **overrides):
    exp = QExperiment(lesson.experiment_config(overrides))
    out = []
    for it in exp.iterates():
        out.append(it)
        if it.k >= n:
            return exp, out


def test_single_state_paths_equal_the_batched_ones(rng):
    p = Pendulum()
    x = rng.uniform(p.x_low * 1.1, p.x_high * 1.1, size=(500, 2))
    u = rng.uniform(-4, 4, size=(500, 1))
    np.testing.assert_array_equal(np.array([p.step_one(xi, ui[0]) for xi, ui in zip(x, u)]), p.step(x, u))
    for basis in (Interpolation(Grid(p.x_low, p.x_high, (21, 11))), TileCoding(p.x_low, p.x_high, (6, 6), 4)):
        cols, w = basis.weights(x)
        one = [basis.weights_one(xi) for xi in x]
        np.testing.assert_array_equal(np.array([c for c, _ in one]), cols)
        np.testing.assert_allclose(np.array([wi for _, wi in one]), w, rtol=0, atol=1e-15)


@pytest.mark.slow
def test_q_learning_swings_up_and_its_q_approaches_fuzzy_q_iteration():
    """Fixed seed 1, the lesson's 400 episodes of 3 s (240 000 samples) with replay."""
    fuzzy = QExperiment(resolve("pendulum-fuzzy-q-iteration").experiment_config(
        {"approximator.grid": [21, 11], "actions": [-3, 0, 3]}))
    for it in fuzzy.iterates():
        if fuzzy.done(it):
            break
    V_fuzzy = it.theta.max(axis=1)
    exp, its = iterates(QL, 400)
    distance = {it.k: np.linalg.norm(it.theta.max(axis=1) - V_fuzzy) / np.linalg.norm(V_fuzzy)
                for it in its if it.k in (1, 50, 100, 200, 400)}
    assert list(distance.values()) == sorted(distance.values(), reverse=True)  # 0.98, 0.78, 0.71, 0.60, 0.51
    assert distance[400] < 0.6
    rollout = exp.evaluate(its[-1].theta)
    assert rollout.success and rollout.time_to_goal_s < 1.5  # from [−π, 0], pointing down at rest
    assert np.abs(rollout.u).max() <= 3.0
    assert its[-1].diagnostics["samples"] == 400 * 600


@pytest.mark.slow
def test_sarsa_improves_its_episodes():
    _, its = iterates(resolve("pendulum-sarsa"), 1000)
    r = np.array([it.diagnostics["episode_return"] for it in its])
    assert r[500:].mean() > r[:100].mean() + 300  # about −2446 → −2049 for seed 1 (episodes from the bottom)
    exp = QExperiment(resolve("pendulum-sarsa").experiment_config())
    assert np.abs(exp.evaluate(its[-1].theta).u).max() <= 3.0
    assert its[-1].diagnostics["epsilon"] == pytest.approx(0.05)


def test_same_seed_same_learning_curve_and_another_seed_another():
    curves = [[it.diagnostics["episode_return"] for it in iterates(QL, 15, **{"seed": s})[1]] for s in (3, 3, 4)]
    assert curves[0] == curves[1] and curves[0] != curves[2]


def test_an_online_learner_on_a_basis_it_cannot_use_is_refused():
    with pytest.raises(ConfigError, match="q_learning needs interpolation, rbf or tiles"):
        QL.experiment_config({"approximator.type": "mlp"})


def online_on(plant_name: str, algorithm: str, **more):
    """The Q-learning lesson's settings moved to another plant: its goal, start and weights sized to it."""
    from lab.systems import PLANTS

    p = PLANTS[plant_name]()
    n, upright = len(p.state_names), [float(v) for v in p.upright]
    return QL.experiment_config({"system": plant_name, "algorithm.name": algorithm, "reward.q": [1.0] * n,
                                 "approximator.grid": [5] * n, "evaluation.initial_state": upright,
                                 "evaluation.goal_center": upright, "evaluation.goal_radius": [0.1] * n,
                                 "actions": [float(p.u_low[0]), 0.0, float(p.u_high[0])],
                                 **({"approximator.type": "rbf"} if algorithm == "actor_critic" else {}), **more})


@pytest.mark.parametrize("plant", ["cartpole", "acrobot", "cart", "wheeled_pendulum"])
def test_the_online_learners_run_on_every_plant_of_one_input_readable_where_no_compiled_episode_exists(plant):
    """Declared features, not the plant's name: only the pendulum's compiled step is the online episodes' (the
    acrobot has a compiled step too, for the greedy rollouts: its online episodes are the readable loop's)."""
    from lab.compiled import ONLINE_STEPS

    assert ONLINE_STEPS == ("pendulum",)
    for algorithm in ("q_learning", "sarsa", "actor_critic"):
        exp = QExperiment(online_on(plant, algorithm, seed=2))
        assert exp.environment.compiled is None, f"{algorithm} on {plant} would run the pendulum's kernel"
        returns = [it.diagnostics["episode_return"] for it in islice(exp.iterates(), 2)]
        again = [it.diagnostics["episode_return"]
                 for it in islice(QExperiment(online_on(plant, algorithm, seed=2)).iterates(), 2)]
        assert returns == again and all(np.isfinite(r) and r <= 0 for r in returns), (algorithm, returns)
    assert QExperiment(QL.experiment_config()).environment.compiled is not None  # the pendulum's own


def test_an_online_learner_on_a_plant_or_reward_it_cannot_use_is_refused_in_words():
    with pytest.raises(ConfigError, match="q_learning needs a nonlinear plant of one bounded input with a quadratic"):
        online_on("cleaning_robot", "q_learning")
    with pytest.raises(ConfigError, match="reward.type: the online learners learn from the quadratic reward "
                                          r"\(got 'height'\)"):
        online_on("acrobot", "sarsa", **{"reward.type": "height"})


def test_sarsas_replay_targets_use_the_stored_next_action_and_q_learnings_the_best():
    """Replayed SARSA: δ = r + γ Q̂(x', u'_stored) − Q̂(x, u), the u' the policy of then chose; Q-learning: max."""
    from lab.algorithms.online import ReplayBuffer
    from lab.algorithms.td_control import _replay

    rng = np.random.default_rng(0)
    theta = rng.normal(size=(4, 3))
    b = ReplayBuffer(8, 2)
    b.add([0, 1], [0.25, 0.75], 2, -1.0, [2, 3], [0.5, 0.5], 0)  # u' = 0 stored, though action 1 is best there
    q_next_all = 0.5 * theta[2] + 0.5 * theta[3]
    q = 0.25 * theta[0, 2] + 0.75 * theta[1, 2]
    for on_policy, q_next in ((True, q_next_all[0]), (False, q_next_all.max())):
        t = theta.copy()
        _replay(t, b, np.array([0]), 0.9, 0.1, on_policy)
        delta = -1.0 + 0.9 * q_next - q
        np.testing.assert_allclose(t[[0, 1], 2] - theta[[0, 1], 2], 0.1 * delta * np.array([0.25, 0.75]))
    assert q_next_all[0] != q_next_all.max()  # the two targets differ on this transition


@pytest.mark.slow
def test_replay_helps_sarsa_from_uniform_starts_and_hurts_it_from_the_bottom():
    """What the SARSA lesson says of replay (seeds 0–4): from uniform starts no seed swings up without it and four
    do with it; from the bottom, where every seed swings up without replay (9 of 0–9), none does with it: its
    replayed targets are those of the near-random policies of the first episodes."""
    lesson = resolve("pendulum-sarsa")

    def swings_up(**overrides) -> int:
        count = 0
        for seed in range(5):
            exp, its = iterates(lesson, 1000, seed=seed, **overrides)
            count += bool(exp.evaluate(its[-1].theta).success)
        return count

    assert swings_up(**{"online.start": "uniform", "online.replay": True}) >= 3
    assert swings_up(**{"online.start": "uniform"}) == 0
    assert swings_up(**{"online.replay": True}) <= 1


def test_q_learning_runs_on_every_linear_basis_and_the_rbf_path_is_the_batched_one(rng):
    from lab.approximators import RBF

    p = Pendulum()
    rbf = RBF(Grid(p.x_low, p.x_high, (15, 9)), 1.0)
    x = rng.uniform(p.x_low, p.x_high, size=(50, 2))
    np.testing.assert_allclose(np.array([rbf.weights_one(xi)[1] for xi in x]), rbf.features(x), rtol=1e-12)
    for kind in ("interpolation", "tiles", "rbf"):
        _, its = iterates(QL, 2, **{"approximator.type": kind, "approximator.grid": [9, 7], "online.episode_s": 0.5})
        assert its[-1].theta.shape[1] == 3 and np.abs(its[-1].theta).max() > 0, kind


def test_episodes_start_where_the_lesson_says():
    _, its = iterates(QL, 3, **{"online.start": "fixed"})
    assert all(np.allclose(it.trajectory[0], [-np.pi, 0.0]) for it in its)
    _, its = iterates(QL, 3)
    starts = np.array([it.trajectory[0] for it in its])
    assert len({tuple(s) for s in starts}) == 3 and len(its[0].trajectory) == 601


def test_recording_holds_the_episodes_on_an_episode_timeline(tmp_path):
    config = QL.experiment_config({"algorithm.max_iter": 12})
    result = run_lesson(QL.id, config, tmp_path, show_progress=False)
    data = read_recording(tmp_path / "run.rrd")
    for name in ("episode_return", "epsilon", "alpha", "td_abs_mean", "td_abs_max", "samples"):
        batches = data[f"/diagnostics/{name}"]
        ks = np.concatenate([b.column("episode").to_numpy() for b in batches])
        assert sorted(ks.tolist()) == list(range(1, 13)), name
    returns = np.concatenate([b.column("Scalars:scalars").flatten().to_numpy() for b in data["/diagnostics/episode_return"]])
    np.testing.assert_allclose(sorted(returns), sorted(h["episode_return"] for h in result.summary["history"]))
    assert "/surfaces/V" in data and "/rollout/signals/alpha" in data


STALLING = {"gamma": 0.97, "online.decision_steps": 6, "online.sigma": 1.0}  # the lesson's "try this", 400 episodes


def actor_critic_runs(seeds, episodes: int, **overrides) -> dict:
    """The actor-critic lesson per seed: (experiment, iterates, greedy rollout), computed once."""
    lesson = resolve("pendulum-actor-critic")
    out = {}
    for seed in seeds:
        exp, its = iterates(lesson, episodes, seed=seed, **overrides)
        out[seed] = exp, its, exp.evaluate(its[-1].theta)
    return out


@pytest.fixture(scope="module")
def actor_critic_seeds():
    return actor_critic_runs(range(10), 1000)


@pytest.mark.slow
def test_actor_critic_improves_on_every_seed_and_respects_the_input_bounds(actor_critic_seeds, rng):
    for seed, (exp, its, rollout) in actor_critic_seeds.items():
        r = np.array([it.diagnostics["episode_return"] for it in its])
        assert r[-100:].mean() > r[:50].mean() + 2000, seed  # e.g. seed 0: −6958 → −2669 (with σ = 3 noise)
        x = rng.uniform(exp.system.x_low, exp.system.x_high, size=(2000, 2))
        u = exp.policy(its[-1].theta)(x)
        assert u.shape == (2000, 1) and np.abs(u).max() <= 3.0
        assert np.abs(rollout.u).max() <= 3.0


@pytest.mark.slow
def test_the_lessons_settings_swing_up_for_at_least_eight_of_seeds_0_to_9(actor_critic_seeds):
    """The lesson's default (γ = 0.99, 15 ms holds, σ = 3, 1000 episodes): measured 10 of 10 here, 20 of 20 on
    seeds 10–29; the issue's bar, 8 of 10, leaves room for another machine's last bits."""
    up = [seed for seed, (_, _, ro) in actor_critic_seeds.items() if ro.success]
    assert len(up) >= 8, up


@pytest.mark.slow
def test_the_stalling_settings_mostly_find_the_local_optimum_at_about_2_3_rad():
    """The lesson's "try this": γ = 0.97, 30 ms holds, σ = 1, 400 episodes. Which seeds swing up depends on the last
    bits of the arithmetic (this machine: 6 and 8); that few do and that most others hold ≈ 2.2–2.4 rad does not."""
    runs = actor_critic_runs(range(10), 400, **STALLING)
    up = [seed for seed, (_, _, ro) in runs.items() if ro.success]
    held = [seed for seed, (_, _, ro) in runs.items()
            if not ro.success and abs(abs(ro.x[-1, 0]) - 2.39) < 0.2 and abs(ro.x[-1, 1]) < 0.5]
    assert 1 <= len(up) <= 5, up
    assert len(held) >= 4, held


def test_held_actions_are_the_plant_stepped_several_times(rng):
    from lab.systems.held import Held

    p = Pendulum()
    held = Held(p, 6)
    x = rng.uniform(p.x_low, p.x_high, size=(50, 2))
    u = rng.uniform(-3, 3, size=(50, 1))
    expected = x
    for _ in range(6):
        expected = p.step(expected, u)
    np.testing.assert_array_equal(held.step(x, u), expected)
    assert held.dt == pytest.approx(0.03) and held.u_high[0] == 3.0
    np.testing.assert_array_equal(held.step_one(x[0], u[0, 0]), expected[0])
