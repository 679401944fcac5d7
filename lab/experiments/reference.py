"""Reference solutions the lessons compare against, computed once per process (lru_cache)."""

import json
from functools import lru_cache

import numpy as np

from lab.algorithms.evaluation import batched_rewards
from lab.experiments.lqr import LQRExperiment
from lab.experiments.q import QExperiment
from lab.spec.config import make_config


@lru_cache(maxsize=2)
def fuzzy_reference(system_name: str = "pendulum") -> tuple[QExperiment, np.ndarray]:
    """The fuzzy-Q-iteration swing-up of problems.md (41 × 21, 5 actions, γ = 0.98), solved to 1e-5: the
    near-optimal reference that the LQR and online lessons compare against."""
    cfg = make_config({"system": system_name, "gamma": 0.98, "actions": [-3, -1, 0, 1, 3],
                       "algorithm": {"name": "fuzzy_q_iteration", "tol": 1e-5, "max_iter": 5000},
                       "approximator": {"type": "interpolation", "grid": [41, 21]}})
    exp = QExperiment(cfg)
    for it in exp.iterates():
        if exp.done(it):
            break
    return exp, it.theta


def swing_up_reference(exp: LQRExperiment) -> dict[str, np.ndarray]:
    """`fuzzy_swing_up` for the plant and the goal of an LQR experiment."""
    return fuzzy_swing_up(exp.config.system, exp.config.evaluation.model_dump_json())


@lru_cache(maxsize=4)
def fuzzy_swing_up(system_name: str, evaluation_json: str) -> dict[str, np.ndarray]:
    """The fuzzy-Q-iteration swing-up of problems.md (`fuzzy_reference`), for comparison with LQR.

    Returns its greedy policy map (action indices on its grid), the actions, and its region of
    attraction on the LQR lessons' ROA grid under the same goal and duration.
    """
    exp, theta = fuzzy_reference(system_name)
    _, policy_map = exp.surfaces(theta)
    lqr_cfg = make_config({"system": system_name, "gamma": 1.0, "algorithm": {"name": "lqr"},
                           "evaluation": json.loads(evaluation_json)})
    inside = LQRExperiment(lqr_cfg).region_of_attraction(exp.q_function(theta).policy)
    return {"policy_map": policy_map, "actions": exp.problem.actions, "region_of_attraction": inside}


def reference_return(exp: QExperiment, starts: int = 200) -> float:
    """Mean discounted return, over an online lesson's episode starts, of fuzzy Q-iteration's near-optimal policy.

    The rollouts do not depend on γ: their rewards are computed once per plant, start rule and reward (cached), and
    each γ only weighs them."""
    cfg = exp.config
    starts_of = "uniform" if cfg.online.start == "uniform" else tuple(cfg.evaluation.initial_state)
    r = _reference_rewards(cfg.system, cfg.online.decision_steps, starts_of, starts, cfg.online.episode_s,
                           cfg.reward.model_dump_json(), exp)
    return float((r @ cfg.gamma ** np.arange(r.shape[1])).mean())


_REWARDS: dict = {}


def _reference_rewards(system_name, hold, starts_of, starts, episode_s, reward_json, exp) -> np.ndarray:
    key = (system_name, hold, starts_of, starts, episode_s, reward_json)
    if key not in _REWARDS:
        ref, theta = fuzzy_reference(system_name)
        s = exp.system
        if starts_of == "uniform":
            x0 = np.random.default_rng(12345).uniform(s.x_low, s.x_high, (starts, len(s.x_low)))
        else:
            x0 = np.array([starts_of], float)
        if len(_REWARDS) >= 16:
            _REWARDS.pop(next(iter(_REWARDS)))
        _REWARDS[key] = batched_rewards(s, ref.q_function(theta).policy, exp.reward, x0, episode_s)
    return _REWARDS[key]
