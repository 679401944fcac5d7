"""The model-free LQR learners: they reach the aircraft's DARE gain from data alone, and they are given
no more of the model than their sources allow (Q-learning: nothing; HDP: B, never A)."""

import inspect

import numpy as np
import pytest

from lab.algorithms import adp_lqr, errors, lqr
from lab.experiments import LQRExperiment
from lab.lessons import resolve
from lab.systems.aircraft import Aircraft

Q, R = np.eye(5), np.eye(2)
K0 = resolve("aircraft-q-learning").experiment_config().lqr.initial_gain


class SealedPlant:
    """A simulator that only measures: reading its A or B (or anything else) fails the test."""

    def __init__(self):
        plant = Aircraft()
        self._step = plant.step  # the bound method keeps the model out of the learner's reach
        self.calls = 0

    def measure(self, x, u):
        self.calls += 1
        return -(np.einsum("ni,ni->n", x, x) + np.einsum("ni,ni->n", u, u)), self._step(x, u)

    def __getattr__(self, name):
        raise AssertionError(f"the learner read the plant's {name!r}")


def dare_gain():
    p = Aircraft()
    return lqr.dlqr(p.A, p.B, Q, R)[0]


def relative_error(K):
    K_star = dare_gain()
    return np.linalg.norm(K - K_star) / np.linalg.norm(K_star)


def run_to(gen, tol, max_iter):
    for it in gen:
        if it.delta <= tol or it.k >= max_iter:
            return it


def test_q_learning_reaches_the_dare_gain_from_measurements_only():
    plant = SealedPlant()
    it = run_to(adp_lqr.q_policy_iteration(plant.measure, 5, 2, K0, gamma=1.0, noise=0.1, samples=100,
                                           rng=np.random.default_rng(0)), tol=1e-8, max_iter=30)
    assert relative_error(it.K) < 0.01
    assert relative_error(it.K) < 1e-8  # noise-free measurements: each step is Hewer's, exactly
    assert it.k <= 10 and plant.calls == it.k
    assert "A" not in inspect.signature(adp_lqr.q_policy_iteration).parameters
    assert "B" not in inspect.signature(adp_lqr.q_policy_iteration).parameters


def test_q_value_iteration_reaches_the_dare_gain_from_zero_without_a_stabilizing_gain_or_the_model():
    """ADHDP from H₀ = 0 and K₀ = 0 on the aircraft, which is open-loop unstable (|λ| = 1.72): the gain that
    Q-learning by policy iteration cannot start from (above) is where value iteration starts."""
    assert np.abs(np.linalg.eigvals(Aircraft().A)).max() > 1.7
    plant = SealedPlant()
    it = run_to(adp_lqr.q_value_iteration(plant.measure, 5, 2, gamma=1.0, noise=0.1, samples=100,
                                          rng=np.random.default_rng(0)), tol=1e-9, max_iter=400)
    assert it.delta <= 1e-9 and relative_error(it.K) < 1e-6
    P_star = lqr.dlqr(Aircraft().A, Aircraft().B, Q, R)[1]
    assert np.linalg.norm(it.P - P_star) / np.linalg.norm(P_star) < 1e-6
    assert not {"A", "B", "K0"} & set(inspect.signature(adp_lqr.q_value_iteration).parameters)


def test_q_value_iteration_is_riccati_value_iteration_learned_from_data():
    """On noise-free measurements each fitted H_{j+1} is exactly the Riccati VI's: P_j = lqr.value_iteration's."""
    p = Aircraft()
    learned = adp_lqr.q_value_iteration(SealedPlant().measure, 5, 2, gamma=0.95, rng=np.random.default_rng(2))
    for mine, riccati in zip(learned, lqr.value_iteration(p.A, p.B, Q, R, 0.95)):
        np.testing.assert_allclose(mine.P, riccati.P, rtol=1e-8, atol=1e-8)
        if mine.k == 15:
            break
    with pytest.raises(adp_lqr.NotPersistentlyExciting, match="persistently exciting"):
        next(adp_lqr.q_value_iteration(SealedPlant().measure, 5, 2, noise=0.0))


def test_hdp_reaches_the_dare_gain_with_B_but_never_A():
    plant = SealedPlant()
    it = run_to(adp_lqr.hdp(plant.measure, Aircraft().B, gamma=1.0, noise=0.0, samples=100,
                            rng=np.random.default_rng(0)), tol=1e-6, max_iter=500)
    assert it.delta <= 1e-6, "HDP did not converge"
    assert relative_error(it.K) < 0.01
    P_star = lqr.dlqr(Aircraft().A, Aircraft().B, Q, R)[1]
    assert np.linalg.norm(it.P - P_star) / np.linalg.norm(P_star) < 0.01
    assert "A" not in inspect.signature(adp_lqr.hdp).parameters


def test_hdp_value_iteration_decreases_the_error_like_riccati_value_iteration():
    """From P₀ = 0 on noise-free data HDP's critic follows the Riccati iterates: its error falls monotonically."""
    plant = SealedPlant()
    errors = []
    P_star = lqr.dlqr(Aircraft().A, Aircraft().B, Q, R)[1]
    for it in adp_lqr.hdp(plant.measure, Aircraft().B, noise=0.0, rng=np.random.default_rng(1)):
        errors.append(np.linalg.norm(it.P - P_star))
        if it.k == 60:
            break
    assert all(b < a + 1e-9 for a, b in zip(errors[5:], errors[6:])) and errors[-1] < 0.05 * errors[5]


def test_no_exploration_noise_is_refused_with_a_message_about_excitation():
    plant = SealedPlant()
    with pytest.raises(adp_lqr.NotPersistentlyExciting, match="persistently exciting.*lqr.noise"):
        next(adp_lqr.q_policy_iteration(plant.measure, 5, 2, K0, noise=0.0))
    with pytest.raises(adp_lqr.NotPersistentlyExciting, match="condition number"):
        next(adp_lqr.q_policy_iteration(plant.measure, 5, 2, K0, noise=0.1, samples=20))  # 20 samples, 28 unknowns
    it = next(adp_lqr.q_policy_iteration(plant.measure, 5, 2, K0, noise=1e-3))  # a little noise is enough
    assert np.all(np.isfinite(it.K))


def test_q_learning_says_when_the_first_gain_does_not_stabilize():
    plant = SealedPlant()
    with pytest.raises((errors.NotStabilizing, errors.Singular), match="does not stabilize"):
        run_to(adp_lqr.q_policy_iteration(plant.measure, 5, 2, np.zeros(10), noise=0.1), tol=0, max_iter=5)


def test_hdp_with_large_probing_noise_stops_with_a_reason_not_nan():
    plant = SealedPlant()
    with pytest.raises(errors.Diverged, match="HDP diverged.*probing noise") as stop:
        run_to(adp_lqr.hdp(plant.measure, Aircraft().B, noise=1.0), tol=0, max_iter=2000)
    assert not stop.value.quantity <= stop.value.threshold  # beyond the bound, or not finite


def test_quadratic_basis_round_trips_a_symmetric_matrix(rng):
    H = rng.normal(size=(4, 4))
    H = H + H.T
    z = rng.normal(size=(50, 4))
    w = np.linalg.lstsq(adp_lqr.quadratic_features(z), np.einsum("ni,ij,nj->n", z, H, z), rcond=None)[0]
    np.testing.assert_allclose(adp_lqr.symmetric_from_weights(w, 4), H, atol=1e-10)


@pytest.mark.parametrize("lesson", ["aircraft-q-learning", "aircraft-q-value-iteration", "aircraft-hdp"])
def test_lessons_learn_the_dare_gain_and_same_seed_same_iterates(lesson):
    config = resolve(lesson).experiment_config()
    runs = []
    for _ in range(2):
        exp = LQRExperiment(config)
        its = []
        for it in exp.iterates():
            its.append(it)
            if exp.done(it):
                break
        runs.append(its)
    assert runs[0][-1].diagnostics["gain_error"] < 0.01
    assert [it.delta for it in runs[0]] == [it.delta for it in runs[1]]
    np.testing.assert_array_equal(runs[0][-1].K, runs[1][-1].K)
    other = LQRExperiment(resolve(lesson).experiment_config({"seed": 7}))
    assert next(other.iterates()).delta != runs[0][0].delta  # the seed reaches the data


def test_the_value_iteration_lesson_draws_policy_iteration_beside_it_and_tells_the_sources_story():
    """From H₀ = 0 value iteration takes hundreds of iterations; policy iteration from the stabilizing K₀ (dashed
    on the page) is at P* within ten. Both end at the DARE gain; without K₀ only value iteration is drawn."""
    exp = LQRExperiment(resolve("aircraft-q-value-iteration").experiment_config())
    history, first_K = [], None
    for it in exp.iterates():
        history.append(it.diagnostics)
        first_K = it.K if first_K is None else first_K
        if exp.done(it):
            break
    assert history[9]["error_pi"] < 1e-8 < 1.0 < history[9]["error"]
    assert 150 < len(history) < 400 and history[-1]["gain_error"] < 1e-6 and history[-1]["gain_error_pi"] < 1e-8
    alone = LQRExperiment(resolve("aircraft-q-value-iteration").experiment_config({"lqr.initial_gain": []}))
    first = next(alone.iterates())
    assert "error_pi" not in first.diagnostics
    np.testing.assert_array_equal(first.K, first_K)  # value iteration's data are the same with or without it
