"""The neural Q-learners' parts: the numpy MLP's gradients against finite differences, its trainers on a known fit,
NFQ's targets and hints, DQN's target and its reproducibility, and the executor's map of jobs."""

import numpy as np
import pytest

from lab.algorithms import dqn, nfq
from lab.approximators.network import Adam, Network, Rprop, fit, huber_grad, mse_grad
from lab.systems import CartPole, WheeledPendulum


@pytest.mark.parametrize("hidden,output", [("tanh", "sigmoid"), ("relu", "linear"), ("tanh", "linear")])
def test_backpropagation_matches_finite_differences(hidden, output):
    rng = np.random.default_rng(0)
    net = Network((5, 7, 6, 2), rng, hidden, output)
    x, y = rng.normal(size=(30, 5)), rng.normal(size=(30, 2))
    pred, acts = net.forward(x)
    grad = net.gradient(acts, mse_grad(pred, y)[1])
    numeric = np.empty_like(grad)
    for i in range(len(grad)):
        w = net.w[i]
        net.w[i] = w + 1e-6
        up = mse_grad(net(x), y)[0]
        net.w[i] = w - 1e-6
        down = mse_grad(net(x), y)[0]
        net.w[i] = w
        numeric[i] = (up - down) / 2e-6
    np.testing.assert_allclose(grad, numeric, atol=1e-8)


def test_the_huber_loss_is_quadratic_inside_kappa_and_linear_outside():
    pred, target = np.array([0.5, 3.0, -4.0]), np.zeros(3)
    loss, d = huber_grad(pred, target)
    assert loss == pytest.approx((0.125 + 2.5 + 3.5) / 3)
    np.testing.assert_allclose(d, np.array([0.5, 1.0, -1.0]) / 3)


@pytest.mark.parametrize("trainer", [lambda net: Rprop(net), lambda net: Adam(net, 1e-2)])
def test_both_trainers_fit_a_smooth_function(trainer):
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, (400, 2))
    y = (np.sin(3 * x[:, 0]) * x[:, 1])[:, None]
    net = Network((2, 20, 1), rng)
    losses = fit(net, trainer(net), x, y, 400)
    assert losses[-1] < 0.02 * losses[0] and losses[-1] < 2e-3


def test_a_copy_is_independent_and_load_copies_back():
    net = Network((3, 4, 2), np.random.default_rng(0))
    twin = net.copy()
    net.w += 1.0
    assert not np.allclose(net(np.ones((1, 3))), twin(np.ones((1, 3))))
    twin.load(net)
    np.testing.assert_array_equal(net(np.ones((1, 3))), twin(np.ones((1, 3))))


def test_nfq_targets_are_one_for_a_fall_and_the_backup_otherwise():
    p, s = WheeledPendulum(), nfq.NFQSettings()
    q = nfq.q_network(p, s, np.random.default_rng(0))
    task = nfq.CostTask()
    x_next = np.array([[0.0, 0.01, 0, 0], [0.5, 0.2, 0, 0], [1.2, 0.0, 0, 0], [0.0, 2.0, 0, 0]])
    c, failed = task.cost(x_next)
    np.testing.assert_array_equal(c, [0.0, 0.01, 1.0, 1.0])
    np.testing.assert_array_equal(failed, [False, False, True, True])
    y = nfq.targets(q, c, failed, x_next, s.gamma)
    backup = c + s.gamma * q.values(x_next).min(axis=1)
    np.testing.assert_allclose(y, np.where(failed, 1.0, backup))
    assert (q.values(x_next) > 0).all() and (q.values(x_next) < 1).all()  # the sigmoid output


def test_nfq_hints_lie_in_the_goal_set_at_near_rest_with_every_action():
    task, s = nfq.CostTask(), nfq.NFQSettings()
    x, u = nfq.hint_to_goal(task, s, np.array(s.actions), 4, np.random.default_rng(0))
    assert task.classify(x)[0].all() and np.abs(x[:, 2:]).max() <= s.hint_speed
    assert set(np.round(u, 6)) == set(np.round(s.actions, 6))


def test_nfq_is_reproducible_and_its_last_iterate_is_the_best_trial():
    s = nfq.NFQSettings(episodes=20, episode_steps=100, check_every=5)
    a = list(nfq.run(WheeledPendulum(), nfq.CostTask(), s, np.random.default_rng(3)))
    b = list(nfq.run(WheeledPendulum(), nfq.CostTask(), s, np.random.default_rng(3)))
    assert all(np.array_equal(i.theta, j.theta) for i, j in zip(a, b, strict=True))
    trials = {it.k: it.diagnostics["trial_stabilized"] for it in a if "trial_stabilized" in it.diagnostics}
    assert sorted(trials) == [5, 10, 15, 20]
    selected = a[-1].diagnostics["selected"]
    assert trials[selected] == max(trials.values())
    assert np.array_equal(a[-1].theta, a[selected - 1].theta)


def test_dqn_bootstraps_on_its_target_network_not_the_online_one(monkeypatch):
    """The algorithm's own targets (dqn.run, spied on): every y = r + γ (1 − e) max Q(x′, ·; w⁻) it regresses on
    reads Q(x′, ·) from the target network w⁻ (the copy it made), not from the network it trains; with w⁻ never
    refreshed here, the online network has moved away from it by then."""
    copies, made_by, used = [], {}, []
    real_copy, real_call, real_targets = Network.copy, Network.__call__, dqn.dqn_targets

    def copy(self):
        copies.append(real_copy(self))
        return copies[-1]

    def call(self, x):
        y = real_call(self, x)
        made_by[id(y)] = (y, self)  # (y kept alive: its id is not reused)
        return y

    def targets(r, gamma, ended, q_next):
        used.append(made_by[id(q_next)][1] if id(q_next) in made_by else None)
        return real_targets(r, gamma, ended, q_next)

    monkeypatch.setattr(Network, "copy", copy)
    monkeypatch.setattr(Network, "__call__", call)
    monkeypatch.setattr(dqn, "dqn_targets", targets)
    s = dqn.DQNSettings(episodes=3, learning_starts=20, hidden=(8,), target_every=10**9)
    list(dqn.run(CartPole(), dqn.BalanceTask(), s, np.random.default_rng(3)))
    assert used and all(net is copies[0] for net in used), f"{len(used)} targets, not all from w⁻"


def test_dqn_is_reproducible_for_a_seed():
    s = dqn.DQNSettings(episodes=8, learning_starts=50, hidden=(16,))
    runs = [list(dqn.run(CartPole(), dqn.BalanceTask(), s, np.random.default_rng(7))) for _ in range(2)]
    assert [it.diagnostics["length"] for it in runs[0]] == [it.diagnostics["length"] for it in runs[1]]
    np.testing.assert_array_equal(runs[0][-1].theta, runs[1][-1].theta)
    assert runs[0][-1].diagnostics["steps"] == sum(it.diagnostics["length"] for it in runs[0])


def _square(v):
    return v * v


def _refuse(v):
    raise ValueError(f"no {v}")


def test_map_jobs_returns_results_in_order_and_raises_a_jobs_error():
    from lab.compute.executor import LocalExecutor, map_jobs

    ex = LocalExecutor(2)
    try:
        assert map_jobs(ex, _square, [(v,) for v in range(7)], timeout=60) == [v * v for v in range(7)]
        with pytest.raises(RuntimeError, match="no 3"):
            map_jobs(ex, _refuse, [(3,)], timeout=60)
    finally:
        ex.close()
