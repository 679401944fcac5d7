"""The online learners' episodes compiled with numba: Q-learning and SARSA (with replay), and actor-critic.

Each function mirrors a readable one, named in its docstring, operation for operation: the plant's RK4 step and
the reward in the same order of floating-point operations, the bases' active features by the same formulas, the
same draws from the same `np.random.Generator` (numba shares its bit generator). What may differ is the order of
the sums of a dot product (numpy's matmul blocks them, a loop here adds them in order), so that runs agree to
rounding, and over many steps in distribution rather than bit for bit (tests/test_compiled.py checks both).

`plan(env, basis)` says whether a learner can use them: the environment's plant has a compiled step (the
pendulum) and the basis is one of interpolation, tile coding or RBFs.
"""

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from lab.algorithms import update_rules

# The learners' update rules, compiled from the functions the readable loops call (one source for each formula)
q_learning_td = njit(cache=True)(update_rules.q_learning_td)
sarsa_td = njit(cache=True)(update_rules.sarsa_td)
td_error = njit(cache=True)(update_rules.td_error)
critic_step = njit(cache=True)(update_rules.critic_step)
actor_step = njit(cache=True)(update_rules.actor_step)

INTERPOLATION, TILES, RBF = 0, 1, 2
NONE_I = np.zeros((1, 1), np.int64)
NONE_F = np.zeros((1, 1))


@dataclass(frozen=True)
class Plan:
    """What the compiled episodes need: the plant's parameters and hold, the reward's weights, the basis record."""

    plant: np.ndarray  # the pendulum's (m g l, b, K²/R, K/R, J, dt, u_max, ω_max)
    hold: int  # plant steps per decision
    reward_q: np.ndarray
    reward_r: float
    basis: tuple  # (kind, F, I, C, A, B): see `basis_record`
    active: int  # features active at a state


def basis_record(basis) -> tuple | None:
    """The basis as arrays the compiled `weights` reads, or None if it has no compiled form.

    interpolation: F = (low, high, spacing), I = (points, strides) per axis, C = the cell's corners (2^d, d),
                   B = their flat offsets; tiles: F = (low, high, width), I = (tiles + 1, strides), A = the tilings'
                   offsets (T, d), B = (T, tiles per tiling); RBF: F = (σ,), I = (centers per axis,), A = the centers
                   per axis (padded)."""
    kind = basis.kind
    if kind == "interpolation":
        g = basis.grid
        return (INTERPOLATION, np.stack([g.low, g.high, g.spacing]),
                np.stack([np.array(g.shape), basis._strides]).astype(np.int64), basis._corners.astype(np.int64),
                NONE_F, basis._corner_offsets.astype(np.int64))
    if kind == "tiles":
        dims = (basis.tiles + 1).astype(np.int64)
        strides = np.array([int(np.prod(dims[k + 1:])) for k in range(len(dims))], np.int64)
        return (TILES, np.stack([basis.low, basis.high, basis.width]), np.stack([dims, strides]), NONE_I,
                np.asarray(basis.offsets, float), np.array([basis.tilings, basis.per_tiling], np.int64))
    if kind == "rbf" and basis.normalized:  # the compiled features are normalized RBFs
        axes = basis.grid.axes
        centers = np.zeros((len(axes), max(len(a) for a in axes)))
        for d, a in enumerate(axes):
            centers[d, :len(a)] = a
        return (RBF, np.asarray(basis.sigma, float)[None], np.array([[len(a) for a in axes]], np.int64), NONE_I,
                centers, np.zeros(1, np.int64))
    return None


def plan(env, basis) -> Plan | None:
    """The compiled episodes' inputs for this environment and basis, or None (then the readable loop runs)."""
    record = basis_record(basis)
    if env.compiled is None or record is None:
        return None
    plant, hold, q, r = env.compiled
    active = {INTERPOLATION: len(record[5]), TILES: int(record[5][0]), RBF: basis.n_features}[record[0]]
    return Plan(np.asarray(plant, float), int(hold), np.asarray(q, float), float(r), record, active)


@njit(cache=True)
def pendulum_step(a, w, u, p, hold):
    """`hold` times lab.systems.pendulum.Pendulum.step_one: RK4 of dt, the angle wrapped, the speed saturated."""
    c_sin, b, c_emf, c_u, J, dt, u_max, w_max = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]
    u = min(max(u, -u_max), u_max)
    for _ in range(hold):
        k1a, k1w = w, (c_sin * math.sin(a) - b * w - c_emf * w + c_u * u) / J
        a2, w2 = a + 0.5 * dt * k1a, w + 0.5 * dt * k1w
        k2a, k2w = w2, (c_sin * math.sin(a2) - b * w2 - c_emf * w2 + c_u * u) / J
        a3, w3 = a + 0.5 * dt * k2a, w + 0.5 * dt * k2w
        k3a, k3w = w3, (c_sin * math.sin(a3) - b * w3 - c_emf * w3 + c_u * u) / J
        a4, w4 = a + dt * k3a, w + dt * k3w
        k4a, k4w = w4, (c_sin * math.sin(a4) - b * w4 - c_emf * w4 + c_u * u) / J
        a += dt / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
        w += dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
        a, w = (a + math.pi) % (2.0 * math.pi) - math.pi, min(max(w, -w_max), w_max)
    return a, w


@njit(cache=True)
def quadratic_reward(x, u, q, r):
    """lab.systems.rewards.quadratic_reward_one: ρ = −Σ_i q_i x_i² − r u²."""
    acc = 0.0
    for i in range(x.shape[0]):
        acc += q[i] * x[i] * x[i]
    return -acc - r * u * u


@njit(cache=True)
def weights(basis, x, cols, w, scratch):
    """The active features of x and their values (`weights_one` of lab/approximators); scratch: (d,) floats."""
    kind, F, I, C, A, B = basis
    d = x.shape[0]
    if kind == INTERPOLATION:  # Interpolation.weights_one
        base = 0
        for k in range(d):
            s = (min(max(x[k], F[0, k]), F[1, k]) - F[0, k]) / F[2, k]
            i = min(int(s), I[0, k] - 2)
            base += i * I[1, k]
            scratch[k] = s - i
        for c in range(C.shape[0]):
            weight = 1.0
            for k in range(d):
                weight *= scratch[k] if C[c, k] else 1.0 - scratch[k]
            cols[c] = base + B[c]
            w[c] = weight
    elif kind == TILES:  # TileCoding.weights on one row
        tilings, per_tiling = B[0], B[1]
        for k in range(d):
            scratch[k] = (min(max(x[k], F[0, k]), F[1, k]) - F[0, k]) / F[2, k]
        for t in range(tilings):
            col = 0
            for k in range(d):
                col += int(math.floor(scratch[k] + A[t, k])) * I[1, k]
            cols[t] = col + t * per_tiling
            w[t] = 1.0 / tilings
    else:  # RBF.features_one: the separable Gaussians' outer product, normalized
        n = 1
        w[0] = 1.0
        for k in range(d):
            m = I[0, k]
            for j in range(n - 1, -1, -1):
                for i in range(m - 1, -1, -1):
                    z = (x[k] - A[k, i]) / F[0, k]
                    w[j * m + i] = w[j] * math.exp(-(z * z))
            n *= m
        total = 0.0
        for i in range(n):
            total += w[i]
        if total == 0.0:  # every Gaussian underflowed: RBF._nearest, 1 at the nearest center
            nearest = 0
            for k in range(d):
                best = 0
                for i in range(I[0, k]):
                    if abs(x[k] - A[k, i]) < abs(x[k] - A[k, best]):
                        best = i
                nearest = nearest * I[0, k] + best
            for i in range(n):
                w[i] = 0.0
            w[nearest], total = 1.0, 1.0
        for i in range(n):
            cols[i] = i
            w[i] /= total


@njit(cache=True)
def q_values(theta, cols, w, out):
    """Q̂(x, u_j) = Σ_i φ_i(x) θ[i, j] over the active features."""
    for j in range(theta.shape[1]):
        acc = 0.0
        for c in range(cols.shape[0]):
            acc += w[c] * theta[cols[c], j]
        out[j] = acc


@njit(cache=True)
def epsilon_greedy(q, eps, rng):
    """lab.algorithms.online.epsilon_greedy: a random action with probability ε, else the first maximum."""
    if rng.random() < eps:
        return rng.integers(0, q.shape[0])
    return np.argmax(q)


@njit(cache=True)
def td_episode(theta, x0, steps, u_values, gamma, alpha, eps, on_policy, rng, plant, hold, reward_q, reward_r,
               basis, active, replay_batch, buffer, buffer_state):
    """One episode of lab.algorithms.td_control.run (Q-learning, or SARSA with on_policy), θ updated in place.

    buffer = (cols, w, u, r, cols_next, w_next, u_next) arrays of the replay memory, buffer_state = [head, size];
    returns (discounted return, Σ|δ|, max |δ|) and fills the visited states into a (steps + 1, d) array."""
    d, m = x0.shape[0], theta.shape[1]
    states = np.empty((steps + 1, d))
    x, x_next = x0.copy(), np.empty(d)
    cols, w = np.empty(active, np.int64), np.empty(active)
    cols_next, w_next = np.empty(active, np.int64), np.empty(active)
    q, q_next = np.empty(m), np.empty(m)
    scratch = np.empty(d)
    b_cols, b_w, b_u, b_r, b_cols_next, b_w_next, b_u_next = buffer
    q_r, q_n, deltas = np.empty(replay_batch), np.empty(m), np.empty(replay_batch)
    weights(basis, x, cols, w, scratch)
    q_values(theta, cols, w, q)
    u = epsilon_greedy(q, eps, rng)
    states[0] = x
    ret, td_abs, td_max = 0.0, 0.0, 0.0
    for t in range(steps):
        r = quadratic_reward(x, u_values[u], reward_q, reward_r)
        x_next[0], x_next[1] = pendulum_step(x[0], x[1], u_values[u], plant, hold)
        weights(basis, x_next, cols_next, w_next, scratch)
        q_values(theta, cols_next, w_next, q_next)
        if on_policy:
            u_next = epsilon_greedy(q_next, eps, rng)
            delta = sarsa_td(q, u, r, gamma, q_next, u_next)
        else:
            u_next = 0
            delta = q_learning_td(q, u, r, gamma, q_next)
        step = alpha * delta
        for c in range(active):
            theta[cols[c], u] += step * w[c]
        if replay_batch:
            head = buffer_state[0]
            b_cols[head], b_w[head], b_u[head], b_r[head] = cols, w, u, r
            b_cols_next[head], b_w_next[head], b_u_next[head] = cols_next, w_next, u_next
            buffer_state[0] = (head + 1) % b_u.shape[0]
            buffer_state[1] = min(buffer_state[1] + 1, b_u.shape[0])
            picks = rng.integers(0, buffer_state[1], replay_batch)
            for n in range(replay_batch):  # all targets from θ before the batch's updates (td_control._replay)
                i = picks[n]
                acc = 0.0
                for c in range(active):
                    acc += b_w[i, c] * theta[b_cols[i, c], b_u[i]]
                q_r[n] = acc
                q_values(theta, b_cols_next[i], b_w_next[i], q_n)
                deltas[n] = td_error(q_r[n], b_r[i], gamma, q_n[b_u_next[i]] if on_policy else q_n.max())
            for n in range(replay_batch):
                i = picks[n]
                for c in range(active):
                    theta[b_cols[i, c], b_u[i]] += alpha * deltas[n] * b_w[i, c]
        ret += gamma ** float(t) * r
        td_abs += abs(delta)
        td_max = max(td_max, abs(delta))
        x, x_next = x_next, x
        cols, cols_next = cols_next, cols
        w, w_next = w_next, w
        q_values(theta, cols, w, q)  # Q̂_{k+1}(x_{k+1}, ·)
        u = u_next if on_policy else epsilon_greedy(q, eps, rng)
        states[t + 1] = x
    return ret, td_abs, td_max, states


@njit(cache=True)
def actor_critic_episode(theta, vartheta, x0, steps, gamma, alpha_c, alpha_a, sigma, u_low, u_high, rng, plant,
                         hold, reward_q, reward_r, basis, active):
    """One episode of lab.algorithms.actor_critic.run, θ and ϑ updated in place."""
    d = x0.shape[0]
    states = np.empty((steps + 1, d))
    x, x_next = x0.copy(), np.empty(d)
    cols, phi = np.empty(active, np.int64), np.empty(active)
    cols_next, phi_next = np.empty(active, np.int64), np.empty(active)
    scratch = np.empty(d)
    weights(basis, x, cols, phi, scratch)
    states[0] = x
    ret, td_abs, td_max = 0.0, 0.0, 0.0
    for t in range(steps):
        h = 0.0
        for c in range(active):
            h += phi[c] * vartheta[cols[c]]
        h = min(max(h, u_low), u_high)
        u = min(max(h + sigma * rng.standard_normal(), u_low), u_high)
        du = u - h
        r = quadratic_reward(x, u, reward_q, reward_r)
        x_next[0], x_next[1] = pendulum_step(x[0], x[1], u, plant, hold)
        weights(basis, x_next, cols_next, phi_next, scratch)
        v, v_next = 0.0, 0.0
        for c in range(active):
            v += phi[c] * theta[cols[c]]
            v_next += phi_next[c] * theta[cols_next[c]]
        delta = td_error(v, r, gamma, v_next)
        for c in range(active):
            theta[cols[c]] += critic_step(alpha_c, delta, phi[c])
            vartheta[cols[c]] += actor_step(alpha_a, delta, du, phi[c])
        ret += gamma ** float(t) * r
        td_abs += abs(delta)
        td_max = max(td_max, abs(delta))
        x, x_next = x_next, x
        cols, cols_next = cols_next, cols
        phi, phi_next = phi_next, phi
        states[t + 1] = x
    return ret, td_abs, td_max, states
