"""Approximate Q-learning and SARSA with a linear basis and ε-greedy exploration, one Iterate per episode.

    Q̂(x, u_j) = φ(x)ᵀ θ_j,        θ_{u_k} ← θ_{u_k} + α_k δ_k φ(x_k)

    Q-learning (off-policy):  δ_k = r_{k+1} + γ max_u' Q̂(x_{k+1}, u') − Q̂(x_k, u_k)
    SARSA (on-policy):        δ_k = r_{k+1} + γ Q̂(x_{k+1}, u_{k+1}) − Q̂(x_k, u_k),  u_{k+1} ε-greedy

with ε_k and α_k decaying per episode. Each step starts from θ_{k+1}: Q̂(x_{k+1}, ·) is re-read after
the update, and Q-learning picks its next action ε-greedily in it (SARSA's u_{k+1}, being part of its
target, is picked in θ_k, as in Sutton & Barto's Algorithm 6.1). Both may also replay: after each step, a
mini-batch of stored transitions gets the same update, all at once (np.add.at). SARSA replays its stored
quintuples (x, u, r, x', u'): the target r + γ Q̂(x', u') uses the action u' that the policy of *then* chose,
not the current one's, so a replayed SARSA learns a mixture of its past policies' Q-functions (the goalkeeper
robot of the course's SARSA demo replays all the same; S. Adam et al., IEEE SMC-C 42(2), 2012). Source:
L. Buşoniu et al., *Reinforcement Learning and Dynamic Programming Using Function
Approximators*, CRC 2010, Sec. 3.5 and 4.4 (approximate Q-learning and SARSA); C. Watkins 1989;
G. Rummery, M. Niranjan 1994; L.-J. Lin 1992 (experience replay).
"""

from collections.abc import Iterator

import numpy as np

from lab.algorithms.iterate import Iterate
from lab.algorithms.online import Environment, ReplayBuffer, Schedule, epsilon_greedy
from lab.algorithms.plugins import is_replaced, pluggable
from lab.algorithms.update_rules import q_learning_td, sarsa_td, td_error


def run(env: Environment, basis, actions: np.ndarray, gamma: float, alpha: Schedule, epsilon: Schedule,
        rng: np.random.Generator, on_policy: bool = False, replay_batch: int = 0,
        replay_capacity: int = 100_000, compiled: bool = True) -> Iterator[Iterate]:
    """Q-learning (on_policy=False) or SARSA (on_policy=True) on any linear basis with `weights_one(x) -> (cols, w)`:
    the active features of x (a few for interpolation and tiles, all of them for RBFs) and their values.

    Each episode runs compiled (lab/compiled/online.py: the same updates, operation for operation) when the plant
    and the basis have a compiled form, `compiled` is not turned off and the TD step is the lab's own; else the
    readable `_episode` below."""
    u_values = [a[0] if len(a) == 1 else a for a in np.asarray(actions, float)]
    theta = np.zeros((basis.n_features, len(u_values)))
    fast = _compiled_episodes(env, basis, len(u_values), replay_batch, replay_capacity) \
        if compiled and not is_replaced(q_learning_step) else None
    buffer = None
    samples = 0
    for k in range(10**12):
        eps, a_k = epsilon(k), alpha(k)
        theta_before = theta.copy()
        x = env.reset(rng)
        if fast is not None:
            ret, td_abs, td_max, states = fast(theta, x, np.array(u_values, float), gamma, a_k, eps, on_policy, rng)
        else:
            if replay_batch and buffer is None:
                buffer = ReplayBuffer(replay_capacity, len(basis.weights_one(x)[0]))
            ret, td_abs, td_max, states = _episode(env, basis, theta, x, u_values, gamma, a_k, eps, on_policy, rng,
                                                   buffer, replay_batch)
        samples += env.steps
        yield Iterate(k=k + 1, delta=float(np.abs(theta - theta_before).max()), theta=theta.copy(),
                      diagnostics={"episode_return": ret, "length": env.steps, "epsilon": eps, "alpha": a_k,
                                   "td_abs_mean": td_abs / env.steps, "td_abs_max": td_max, "samples": samples},
                      trajectory=np.asarray(states))


def _episode(env: Environment, basis, theta: np.ndarray, x, u_values, gamma: float, a_k: float, eps: float,
             on_policy: bool, rng: np.random.Generator, buffer: ReplayBuffer | None, replay_batch: int):
    """One episode from x, θ updated in place: (discounted return, Σ|δ|, max |δ|, the states visited)."""
    cols, w = basis.weights_one(x)
    w = np.asarray(w)
    q = w @ theta[cols]
    u = epsilon_greedy(q, eps, rng)
    states, ret, td_abs, td_max = [x], 0.0, 0.0, 0.0
    for t in range(env.steps):
        r = env.reward(x, u_values[u])
        x_next = env.step(x, u_values[u])
        cols_next, w_next = basis.weights_one(x_next)
        w_next = np.asarray(w_next)
        q_next = w_next @ theta[cols_next]  # Q̂_k(x_{k+1}, ·)
        if on_policy:
            u_next = epsilon_greedy(q_next, eps, rng)  # SARSA's u_{k+1} is in its target: chosen from θ_k
            delta = sarsa_td(q, u, r, gamma, q_next, u_next)
            step = a_k * delta
        else:
            delta = q_learning_td(q, u, r, gamma, q_next)
            step = q_learning_step(q, u, r, q_next, gamma, a_k)
        theta[cols, u] += step * w
        if buffer is not None:
            buffer.add(cols, w, u, r, cols_next, w_next, u_next if on_policy else 0)
            _replay(theta, buffer, buffer.sample(replay_batch, rng), gamma, a_k, on_policy)
        ret += gamma**t * r
        td_abs += abs(delta)
        td_max = max(td_max, abs(delta))
        x, cols, w = x_next, cols_next, w_next
        q = w @ theta[cols]  # Q̂_{k+1}(x_{k+1}, ·): the next step's values come from the updated θ
        u = u_next if on_policy else epsilon_greedy(q, eps, rng)
        states.append(x)
    return ret, td_abs, td_max, states


def _compiled_episodes(env: Environment, basis, m: int, replay_batch: int, capacity: int):
    """The compiled episode with this plant, basis and replay memory bound, or None if they have no compiled form."""
    if env.compiled is None:
        return None
    from lab.compiled import call, online

    plan = online.plan(env, basis)
    if plan is None:
        return None
    rows = capacity if replay_batch else 1
    buffer = (np.zeros((rows, plan.active), np.int64), np.zeros((rows, plan.active)), np.zeros(rows, np.int64),
              np.zeros(rows), np.zeros((rows, plan.active), np.int64), np.zeros((rows, plan.active)),
              np.zeros(rows, np.int64))
    buffer_state = np.zeros(2, np.int64)  # head, size

    def episode(theta, x, u_values, gamma, a_k, eps, on_policy, rng):
        return call(online.td_episode, theta, np.asarray(x, float), env.steps, u_values, gamma, a_k, eps, on_policy,
                    rng, plan.plant, plan.hold, plan.reward_q, plan.reward_r, plan.basis, plan.active, replay_batch,
                    buffer, buffer_state)

    return episode


@pluggable
def q_learning_step(q: np.ndarray, u: int, r: float, q_next: np.ndarray, gamma: float, alpha: float) -> float:
    """α δ, the Q-learning step along φ(x_k) of action u_k: δ = r_{k+1} + γ max_u' Q̂(x_{k+1}, u') − Q̂(x_k, u_k)."""
    return alpha * q_learning_td(q, u, r, gamma, q_next)


def _replay(theta: np.ndarray, b: ReplayBuffer, i: np.ndarray, gamma: float, alpha: float,
            on_policy: bool = False) -> None:
    """The Q-learning (or, on_policy, the SARSA) update for a mini-batch of stored transitions at once (repeated
    indices add up): the target's next value is max_u' Q̂(x', u'), or Q̂(x', u') of the stored u'."""
    q = np.einsum("nc,nc->n", b.w[i], theta[b.cols[i], b.u[i][:, None]])
    q_all = np.einsum("nc,ncm->nm", b.w_next[i], theta[b.cols_next[i]])
    q_next = q_all[np.arange(len(i)), b.u_next[i]] if on_policy else q_all.max(axis=1)
    delta = td_error(q, b.r[i], gamma, q_next)
    np.add.at(theta, (b.cols[i], b.u[i][:, None]), alpha * delta[:, None] * b.w[i])


def q_learning(env, basis, actions, gamma, alpha, epsilon, rng, replay_batch: int = 0) -> Iterator[Iterate]:
    return run(env, basis, actions, gamma, alpha, epsilon, rng, on_policy=False, replay_batch=replay_batch)


def sarsa(env, basis, actions, gamma, alpha, epsilon, rng, replay_batch: int = 0) -> Iterator[Iterate]:
    return run(env, basis, actions, gamma, alpha, epsilon, rng, on_policy=True, replay_batch=replay_batch)
