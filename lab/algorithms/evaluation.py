"""Closed-loop rollouts of a policy on the numpy model: return, success and time to goal."""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GoalRegion:
    """|x − center| ≤ radius component-wise (angles compared wrapped when `angular` says so)."""

    center: np.ndarray
    radius: np.ndarray
    angular: tuple[bool, ...] = ()

    def contains(self, x: np.ndarray) -> np.ndarray:
        d = np.atleast_2d(x) - self.center
        for i, is_angle in enumerate(self.angular):
            if is_angle:
                d[:, i] = (d[:, i] + np.pi) % (2 * np.pi) - np.pi
        return np.all(np.abs(d) <= self.radius, axis=-1)


def goal_region(system, center, radius) -> GoalRegion:
    """The lesson's goal box around `center`, with the plant's angles (unit "rad") compared wrapped."""
    angular = tuple(unit == "rad" for unit in system.state_units)
    return GoalRegion(np.array(center, float), np.array(radius, float), angular)


@dataclass(frozen=True)
class Rollout:
    t: np.ndarray  # (T+1,) times of the states
    x: np.ndarray  # (T+1, n)
    u: np.ndarray  # (T, n_u)
    r: np.ndarray  # (T,)
    discounted_return: float
    success: bool
    time_to_goal_s: float | None


def rollouts(system, policy: Callable[[np.ndarray], np.ndarray], reward, x0: np.ndarray, duration_s: float) -> tuple:
    """Simulate x_{k+1} = f(x_k, h(x_k)) from each row of x0 (S, n) for duration_s, all rows stepped at once.

    Returns (t (T+1,), x (S, T+1, n), u (S, T, n_u), r (S, T)). Row s depends on row s only: the plant, the
    policy and the reward act row by row, so S rollouts at once give what S single ones give."""
    steps = int(round(duration_s / system.dt))
    x0 = np.atleast_2d(np.asarray(x0, float))
    x = np.empty((len(x0), steps + 1, x0.shape[1]))
    x[:, 0] = x0
    us = []
    for k in range(steps):
        uk = np.atleast_2d(policy(x[:, k]))
        x[:, k + 1] = system.step(x[:, k], uk)
        us.append(uk)
    if not us:  # a rollout shorter than one step
        return np.arange(1) * system.dt, x, np.empty((len(x0), 0, 1)), np.empty((len(x0), 0))
    u = np.stack(us, axis=1)
    s, n = x.shape[0], x.shape[2]
    r = reward(x[:, :-1].reshape(s * steps, n), u.reshape(s * steps, -1), x[:, 1:].reshape(s * steps, n))
    return np.arange(steps + 1) * system.dt, x, u, r.reshape(s, steps)


def time_to_goal(t: np.ndarray, inside: np.ndarray) -> float | None:
    """Earliest time after which the trajectory stays in the goal region to the end (None if it ends outside)."""
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(t[0] if outside.size == 0 else t[outside[-1] + 1])


def evaluate_many(system, policy, reward, x0: np.ndarray, duration_s: float, gamma: float, goal: GoalRegion,
                  hold_s: float) -> list[Rollout]:
    """`evaluate` from each row of x0 (S, n) at once, `policy` mapping states (S, n) to inputs row by row (row s
    may be a different policy: the snapshot iterates of a run, evaluated together)."""
    t, x, u, r = rollouts(system, policy, reward, x0, duration_s)
    return judge(t, x, u, r, gamma, goal, hold_s)


def discounted_return(r: np.ndarray, gamma: float) -> np.ndarray:
    """Σ_t γᵗ r_t along the last axis, the first reward undiscounted (t = 0): one rollout's (T,) or many (S, T),
    each row summed on its own (a rollout's return does not depend on which others were rolled out with it)."""
    return np.sum(r * gamma ** np.arange(r.shape[-1]), axis=-1)


def judge(t: np.ndarray, x: np.ndarray, u: np.ndarray, r: np.ndarray, gamma: float, goal: GoalRegion,
          hold_s: float) -> list[Rollout]:
    """Rollouts (x (S, T+1, n), u (S, T, n_u), r (S, T) at times t) with their return, success and time to goal."""
    returns = discounted_return(r, gamma)
    out = []
    for xs, us, rs, ret in zip(x, u, r, returns):
        ttg = time_to_goal(t, goal.contains(xs))
        success = ttg is not None and ttg <= t[-1] - hold_s + 1e-9
        out.append(Rollout(t, xs, us, rs, float(ret), bool(success), ttg))
    return out


def evaluate(system, policy, reward, x0, duration_s: float, gamma: float, goal: GoalRegion, hold_s: float) -> Rollout:
    """Roll the policy out; success = inside the goal region for the whole last hold_s seconds."""
    return evaluate_many(system, policy, reward, np.asarray(x0, float)[None], duration_s, gamma, goal, hold_s)[0]


def final_states_inside(system, policy, x0: np.ndarray, duration_s: float, goal: GoalRegion, hold_s: float) -> np.ndarray:
    """For each row of x0, whether the closed loop is inside the goal over the last hold_s (batched rollouts).

    One vectorized step for all starts per sample time: the region of attraction of a policy on a grid.
    """
    steps = int(round(duration_s / system.dt))
    hold = int(round(hold_s / system.dt))
    x = np.array(x0, float)
    inside = np.ones(len(x), bool)
    with np.errstate(all="ignore"):  # starts that diverge (to inf or nan) are simply outside
        for k in range(steps):
            x = system.step(x, np.atleast_2d(policy(x)))
            if k >= steps - hold - 1:
                inside &= goal.contains(x)
        return inside & np.all(np.isfinite(x), axis=1)


def batched_rewards(system, policy, reward, x0: np.ndarray, duration_s: float) -> np.ndarray:
    """The rewards r_t of the policy from each row of x0 (all starts stepped at once), shape (starts, T)."""
    x = np.array(x0, float)
    out = np.empty((len(x), int(round(duration_s / system.dt))))
    for t in range(out.shape[1]):
        u = np.atleast_2d(policy(x))
        x_next = system.step(x, u)
        out[:, t] = reward(x, u, x_next)
        x = x_next
    return out


def batched_returns(system, policy, reward, x0: np.ndarray, duration_s: float, gamma: float) -> np.ndarray:
    """Discounted return Σ γᵗ r_t of the policy from each row of x0 (all starts stepped at once)."""
    return discounted_return(batched_rewards(system, policy, reward, x0, duration_s), gamma)
