"""The rubric's checks: small pure functions of a run's evidence (evidence.py) and the check's parameters.

Each returns None when the check passes, else one line saying what the run did instead. `CHECKS` holds them by
the name an assignment's `[[tasks.rubric]]` entry gives as `check`; `describe` says in words what one asks.
"""

from collections.abc import Callable

import numpy as np

from lab.algorithms.evaluation import goal_region, time_to_goal
from lab.grading.evidence import Evidence

Check = Callable[..., str | None]
CHECKS: dict[str, Check] = {}
WORDS: dict[str, str] = {}


def check(name: str, words: str):
    """Register a rubric check under `name` (the `check` of an assignment's rubric item), with the words that say
    what it holds (its parameters in braces); they are also its docstring. A check returns None when it holds,
    else why not, in words."""
    def add(fn: Check) -> Check:
        CHECKS[name], WORDS[name] = fn, words
        fn.__doc__ = fn.__doc__ or f"Rubric check `{name}`: {words.replace('{{', '{').replace('}}', '}')}. None when it holds, else why not."
        return fn
    return add


def describe(name: str, params: dict) -> str:
    """The words of check `name` with its parameters filled in (what feedback says the item asks)."""
    return WORDS[name].format(**params)


@check("converged", "the algorithm converges (its stopping rule, not its iteration limit)")
def converged(ev: Evidence) -> str | None:
    s = ev.summary
    return None if s["converged"] else f"it stopped after {s['iterations']} iterations without converging"


def _goal_reached(ev: Evidence) -> tuple[bool, float | None, str]:
    """From the rollout in the recording: (entered the goal region and held it for hold_s, when, why not)."""
    rollout = ev.rollout
    if rollout is None:
        return False, None, "the recording holds no rollout"
    t, x, _ = rollout
    e = ev.config.evaluation
    inside = goal_region(ev.system, e.goal_center, e.goal_radius).contains(x)
    ttg = time_to_goal(t, inside)
    if ttg is None:
        return False, None, f"the rollout from {np.round(e.initial_state, 3).tolist()} ends outside the goal region"
    if ttg > t[-1] - e.hold_s + 1e-9:
        return False, ttg, f"the rollout enters the goal region at {ttg:.2f} s but holds it less than {e.hold_s:g} s"
    return True, ttg, ""


@check("reaches_goal", "the greedy rollout in the recording enters the goal region and holds it")
def reaches_goal(ev: Evidence) -> str | None:
    ok, _, why = _goal_reached(ev)
    return None if ok else why


@check("time_to_goal", "the rollout reaches the goal region (and holds it) within {seconds} s")
def within_time(ev: Evidence, seconds: float) -> str | None:
    ok, ttg, why = _goal_reached(ev)
    if not ok:
        return why
    return None if ttg <= seconds + 1e-9 else f"it reaches the goal region at {ttg:.2f} s, later than {seconds:g} s"


@check("inputs_within", "every input of the rollout stays within the plant's limits")
def inputs_within(ev: Evidence) -> str | None:
    rollout = ev.rollout
    if rollout is None:
        return "the recording holds no rollout"
    _, _, u = rollout
    low, high = np.broadcast_to(ev.system.u_low, u.shape[1:]), np.broadcast_to(ev.system.u_high, u.shape[1:])
    below, above = u < low - 1e-9, u > high + 1e-9
    if not (below.any() or above.any()):
        return None
    j = int(np.flatnonzero((below | above).any(axis=0))[0])
    name = ev.system.input_names[j]
    worst = float(u[:, j].min() if below[:, j].any() else u[:, j].max())
    return f"input {name} reaches {worst:.4g}, outside [{low[j]:g}, {high[j]:g}]"


@check("basis_at_most", "at most {count} basis functions")
def basis_at_most(ev: Evidence, count: int) -> str | None:
    n = int(np.prod(ev.config.approximator.grid))
    return None if n <= count else f"{n} basis functions ({' × '.join(map(str, ev.config.approximator.grid))})"


@check("actions_at_most", "at most {count} actions")
def actions_at_most(ev: Evidence, count: int) -> str | None:
    n = len(ev.config.actions)
    return None if n <= count else f"{n} actions"


@check("iterations_at_most", "at most {count} iterations (episodes, for an online learner)")
def iterations_at_most(ev: Evidence, count: int) -> str | None:
    n = ev.summary["iterations"]
    return None if n <= count else f"{n} iterations"


@check("contracts", "the recorded ‖θ_{{k+1}} − θ_k‖∞ falls at least by γ each sweep (a γ-contraction)")
def contracts(ev: Evidence) -> str | None:
    delta = ev.series("convergence/delta")
    if len(delta) < 2:
        return f"the recording holds {len(delta)} sweeps"
    gamma = ev.config.gamma
    theta = ev.params.get("theta")
    rounding = 64 * np.finfo(float).eps * max(1.0, float(np.abs(theta).max()) if theta is not None else 1.0)
    grew = np.flatnonzero(delta[1:] > gamma * delta[:-1] + rounding)  # differences of θ are rounded to its ulp
    if grew.size == 0:
        return None
    k = int(grew[0]) + 1
    return f"sweep {k + 1}: δ = {delta[k]:.3g} > γ · {delta[k - 1]:.3g}"


@check("cases", "the function agrees with the lab's on every fixed case")
def cases(ev: Evidence) -> str | None:
    failed = [f"{name}: {why}" for name, ok, why in ev.cases if not ok]
    if not ev.cases:
        return "no case was checked"
    return None if not failed else f"{len(failed)} of {len(ev.cases)} cases differ; {failed[0]}"


@check("matches_reference", "the run's final parameters equal the lab's own run's within {tol}")
def matches_reference(ev: Evidence, tol: float) -> str | None:
    if ev.reference is None:
        return "no reference run"
    ours, theirs = ev.reference.params, ev.params
    for key in ours:
        if key not in theirs or theirs[key].shape != ours[key].shape:
            return f"the run's {key} is missing or has another shape"
        err = float(np.max(np.abs(theirs[key] - ours[key]), initial=0.0))
        if not err <= tol:
            return f"final {key} differs from the lab's by {err:.3g} (allowed {tol:g})"
    if ev.summary["iterations"] != ev.reference.summary["iterations"]:
        return f"{ev.summary['iterations']} iterations where the lab's takes {ev.reference.summary['iterations']}"
    return None


@check("fails_below", "the run one step below the submitted {key} (by {step}) no longer reaches the goal")
def fails_below(ev: Evidence, key: str, step: float) -> str | None:
    if ev.probe is None:
        return "no probe run"
    ok, _, _ = _goal_reached(ev.probe)
    return None if not ok else f"{key} = {ev.probe.config.value(key):g} still reaches the goal: the submitted " \
                               "value is not the smallest"

