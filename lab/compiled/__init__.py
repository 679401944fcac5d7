"""Compiled inner loops (numba): the same arithmetic as the readable code they stand for, at machine speed.

The readable versions stay where they are and remain the reference that lessons quote and tests compare with:
the pendulum's `step_one` (lab/systems/pendulum.py), the bases' `weights_one` / `features_one`
(lab/approximators), the TD and actor-critic episodes (lab/algorithms/td_control.py, actor_critic.py), the
Q-iteration sweep `bellman_backup_t` (lab/algorithms/q_iteration.py). A learner uses its compiled episode when
the plant, the basis and the reward have a compiled form (`plan` of lab/compiled/online.py says), else the
readable loop; fuzzy Q-iteration and the greedy rollouts use theirs where it `pays`.

Compiled code is cached on disk beside this package (numba's `cache=True`), so a server pays compilation once
per installation, not per process. Importing a module of this package imports numba; this file does not.
"""

import sys

from lab.common.signals import deferred_signals

ONLINE_STEPS = ("pendulum",)  # the plants' compiled steps (Plant.compiled_step) the online episodes have
ROLLOUT_STEPS = ("pendulum", "acrobot")  # those the greedy rollouts have (lab/compiled/rollouts.py)
BASES = ("interpolation", "tiles", "rbf")  # bases with compiled features

STARTUP_S = 0.6  # what numba costs a process before its first compiled call returns: import 0.25 s, first call 0.34 s


def pays(saved_s: float) -> bool:
    """Whether compiled code is worth its start-up here: numba is loaded in this process already (a worker warms it
    up when it starts: lab/compute/worker.py), or the work ahead saves more than STARTUP_S (a lone `lab run`). The compiled and
    the readable paths give the same results, so the choice changes only the time."""
    return "numba" in sys.modules or saved_s > STARTUP_S


def call(kernel, *args):
    """A compiled kernel called from Python with Ctrl-C and SIGTERM held until it returns. A stop signal's handler
    that raises while numba's dispatcher runs leaves it returning with an exception set (`SystemError:
    CPUDispatcher(...)`) or crashes the process (SIGSEGV); held, the signal is raised as soon as the call returns,
    a few milliseconds later."""
    with deferred_signals():
        return kernel(*args)
