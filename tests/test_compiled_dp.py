"""Fuzzy Q-iteration's compiled sweeps (lab/compiled/dp.py) against the readable sweep (Φ' stored, scipy's mat-vec).

The compiled sweep performs the readable one's floating-point operations in the same order, so every iterate
must be equal bit for bit, on grids of every dimension, from any θ₀, whatever the stopping hint."""

from itertools import islice

import numpy as np
import pytest

from lab.algorithms import fuzzy_q_iteration, q_iteration
from lab.algorithms.plugins import replaced
from lab.algorithms.problem import Problem
from lab.approximators import Grid, Interpolation
from lab.lessons import resolve
from lab.runs.runner import Run
from lab.systems import Acrobot, Pendulum

ACTIONS5 = np.array([[-3.0], [-1.0], [0.0], [1.0], [3.0]])


class Drift:
    """A stand-in plant of any dimension: x' = A x + B u, partly leaving the box (clipped by the basis)."""

    def __init__(self, d: int):
        rng = np.random.default_rng(d)
        self.x_low, self.x_high = -np.ones(d), np.ones(d)
        self.A = np.eye(d) + 0.3 * rng.standard_normal((d, d))
        self.B = rng.standard_normal((d, 1))

    def step(self, x, u):
        return x @ self.A.T + u @ self.B.T


def _problem(system, actions, reward=None):
    reward = reward or (lambda x, u, x_next: -(x ** 2).sum(axis=1) - (u ** 2).sum(axis=1))
    return Problem(system, reward, 0.95, actions)


def _pendulum():
    p = Pendulum()
    return Problem(p, p.reward("quadratic"), 0.98, ACTIONS5)


def _acrobot():
    a = Acrobot()
    return Problem(a, a.reward("quadratic"), 0.98, np.array([[-1.0], [0.0], [1.0]]))


def _iterates(problem, basis, n, **kw):
    return [(it.k, it.delta, it.theta.copy()) for it in islice(q_iteration.run(problem, basis, **kw), n)]


def _assert_same(a, b):
    assert [k for k, _, _ in a] == [k for k, _, _ in b]
    assert [d for _, d, _ in a] == [d for _, d, _ in b]  # the changes, to the last bit
    for (_, _, x), (_, _, y) in zip(a, b):
        assert x.shape == y.shape and np.array_equal(x, y)


@pytest.mark.parametrize("make, shape, sweeps", [
    (_pendulum, (41, 21), 300),
    (_pendulum, (13, 30), 200),  # more columns than rows: the stride is the second axis' size
    (_acrobot, (7, 7, 5, 5), 60),
    (lambda: _problem(Drift(1), np.array([[-0.5], [0.5]])), (17,), 100),
    (lambda: _problem(Drift(3), np.array([[-0.5], [0.0], [0.5]])), (6, 5, 4), 100),
])
def test_compiled_sweeps_equal_the_readable_sweep_bit_for_bit(make, shape, sweeps):
    problem = make()
    basis = Interpolation(Grid(problem.system.x_low, problem.system.x_high, shape))
    theta0 = np.random.default_rng(0).normal(size=(basis.n_features, problem.n_actions))
    for start in (None, theta0):
        _assert_same(_iterates(problem, basis, sweeps, theta0=start, compiled=True),
                     _iterates(problem, basis, sweeps, theta0=start, compiled=False))


def test_the_stopping_hint_changes_no_iterate():
    """Past the first δ ≤ tol a consumer that keeps pulling gets the same sequence."""
    problem = _pendulum()
    basis = Interpolation(Grid(problem.system.x_low, problem.system.x_high, (21, 11)))
    readable = _iterates(problem, basis, 300, compiled=False)
    tol = readable[150][1]  # reached at sweep 151, mid-block
    _assert_same(_iterates(problem, basis, 300, tol=tol, compiled=True), readable)


def test_a_plugged_in_backup_runs_in_place_of_the_compiled_sweeps():
    problem = _pendulum()
    basis = Interpolation(Grid(problem.system.x_low, problem.system.x_high, (11, 7)))
    calls = []

    def backup(theta_t, phi_next, R_t, gamma):
        calls.append(1)
        return q_iteration.bellman_backup_t.reference(theta_t, phi_next, R_t, gamma)

    with replaced({q_iteration.bellman_backup_t: backup}):
        plugged = [(it.k, it.delta, it.theta.copy()) for it in islice(fuzzy_q_iteration.run(problem, basis, compiled=True), 5)]
    assert len(calls) == 5
    _assert_same(plugged, _iterates(problem, basis, 5, compiled=False))


def test_a_runs_snapshots_own_their_theta(tmp_path):
    """Iterates come as views of a block of sweeps; a snapshot kept for the timeline must not pin the block."""
    config = resolve("pendulum-fuzzy-q-iteration").experiment_config({})
    run = Run("pendulum-fuzzy-q-iteration", config, tmp_path / "run", recall=True)
    try:
        while run.step() is not None and run.last.k < 40:
            pass
        assert run.snapshots
        for it in run.snapshots:
            assert it.theta.base is None or it.theta.base.nbytes == it.theta.nbytes
    finally:
        run.close()


def test_a_process_pays_numbas_start_up_only_where_the_sweeps_save_more(tmp_path):
    """A lone `lab run` of the default fuzzy-QI lesson is done before numba would have started (STARTUP_S): it runs
    the readable sweep and rollouts and never imports numba; a grid whose sweeps save more compiles them."""
    import subprocess
    import sys

    script = """
import sys
from itertools import islice
import numpy as np
from lab.algorithms import q_iteration
from lab.compiled import STARTUP_S
from lab.lessons import resolve
from lab.runs.runner import run_lesson
run = run_lesson("pendulum-fuzzy-q-iteration", resolve("pendulum-fuzzy-q-iteration").experiment_config({}),
                 sys.argv[1], show_progress=False)
print(run.summary["iterations"], "numba" in sys.modules)
problem, basis = run.exp.problem, run.exp.basis
small = q_iteration.compiled_saving_s(np.zeros((5, 861)) + 280, np.zeros((5, 861)), 0.98, 1e-5, basis)
large = q_iteration.compiled_saving_s(np.zeros((5, 90601)) + 280, np.zeros((5, 90601)), 0.98, 1e-5, basis)
print(small < STARTUP_S < large)
"""
    out = subprocess.run([sys.executable, "-c", script, str(tmp_path / "run")], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["668", "False", "True"]
