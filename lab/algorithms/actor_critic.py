"""Actor-critic with continuous actions on normalized RBFs (the Delft RL lecture's version), one Iterate per episode.

    critic  V̂(x; θ) = φ(x)ᵀθ,    actor  ĥ(x; ϑ) = sat(φ(x)ᵀϑ)
    u_k = sat(ĥ(x_k) + Δu_k),  Δu_k ~ N(0, σ²)
    Δ_k = r_{k+1} + γ V̂(x_{k+1}) − V̂(x_k)                    (temporal difference)
    θ ← θ + α_c Δ_k φ(x_k),     ϑ ← ϑ + α_a Δ_k Δu_k φ(x_k)

A positive Δ_k says the explored action did better than expected: the actor moves towards it.
Δu_k is the exploration actually applied, u_k − ĥ(x_k), after saturation to the input bounds.
Source: L. Buşoniu, R. Babuška, lecture notes *Reinforcement learning for control*, TU Delft;
I. Grondman et al., "A survey of actor-critic reinforcement learning", IEEE SMC-C 42(6), 2012.
"""

from collections.abc import Iterator

import numpy as np

from lab.algorithms.iterate import Iterate
from lab.algorithms.online import Environment, Schedule
from lab.algorithms.update_rules import actor_step, critic_step, td_error


def run(env: Environment, basis, gamma: float, alpha_critic: Schedule, alpha_actor: Schedule, sigma: float,
        rng: np.random.Generator, compiled: bool = True) -> Iterator[Iterate]:
    """Iterate.theta stacks [θ, ϑ] as an (n_features, 2) array: column 0 the critic, column 1 the actor.

    Each episode runs compiled (lab/compiled/online.py, the same updates) when the plant and the basis have a
    compiled form and `compiled` is not turned off; else the readable `_episode` below."""
    theta = np.zeros(basis.n_features)
    vartheta = np.zeros(basis.n_features)
    fast = _compiled_episodes(env, basis) if compiled else None
    samples = 0
    for k in range(10**12):
        a_c, a_a = alpha_critic(k), alpha_actor(k)
        before = np.column_stack([theta, vartheta])
        x = env.reset(rng)
        episode = fast or _episode
        ret, td_abs, td_max, states = episode(env, basis, theta, vartheta, x, gamma, a_c, a_a, sigma, rng)
        samples += env.steps
        now = np.column_stack([theta, vartheta])
        yield Iterate(k=k + 1, delta=float(np.abs(now - before).max()), theta=now,
                      diagnostics={"episode_return": ret, "length": env.steps, "alpha_critic": a_c,
                                   "alpha_actor": a_a, "sigma": sigma, "td_abs_mean": td_abs / env.steps,
                                   "td_abs_max": td_max, "samples": samples},
                      trajectory=np.asarray(states))


def _episode(env: Environment, basis, theta: np.ndarray, vartheta: np.ndarray, x, gamma: float, a_c: float,
             a_a: float, sigma: float, rng: np.random.Generator):
    """One episode from x, θ and ϑ updated in place: (discounted return, Σ|Δ|, max |Δ|, the states visited)."""
    lo, hi = env.u_low, env.u_high
    phi = basis.features_one(x)
    states, ret, td_abs, td_max = [x], 0.0, 0.0, 0.0
    for t in range(env.steps):
        h = min(max(phi @ vartheta, lo), hi)
        u = min(max(h + sigma * rng.standard_normal(), lo), hi)
        du = u - h
        r = env.reward(x, u)
        x_next = env.step(x, u)
        phi_next = basis.features_one(x_next)
        delta = td_error(phi @ theta, r, gamma, phi_next @ theta)
        theta += critic_step(a_c, delta, phi)
        vartheta += actor_step(a_a, delta, du, phi)
        ret += gamma**t * r
        td_abs += abs(delta)
        td_max = max(td_max, abs(delta))
        x, phi = x_next, phi_next
        states.append(x)
    return ret, td_abs, td_max, states


def _compiled_episodes(env: Environment, basis):
    """The compiled episode with this plant and basis bound, or None if they have no compiled form."""
    if env.compiled is None:
        return None
    from lab.compiled import call, online

    plan = online.plan(env, basis)
    if plan is None:
        return None

    def episode(env, basis, theta, vartheta, x, gamma, a_c, a_a, sigma, rng):
        return call(online.actor_critic_episode, theta, vartheta, np.asarray(x, float), env.steps, gamma, a_c, a_a,
                    sigma, env.u_low, env.u_high, rng, plan.plant, plan.hold, plan.reward_q, plan.reward_r, plan.basis,
                    plan.active)

    return episode


def actor(basis, theta: np.ndarray, u_low: float, u_high: float):
    """The deterministic policy ĥ(x) = sat(φ(x)ᵀϑ), batched: what the greedy rollout and the page use."""
    vartheta = theta[:, 1]
    return lambda x: np.clip(basis.features(np.atleast_2d(x)) @ vartheta, u_low, u_high)[:, None]
