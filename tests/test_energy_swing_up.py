"""The acrobot's classical baseline: energy-based swing-up with an LQR catch (Spong), and what its motor needs."""

import json
import subprocess
import sys

import numpy as np
import pytest

from lab.algorithms import lqr
from lab.algorithms.energy_swing_up import EnergySwingUp, sampled_linearization
from lab.experiments import SwingUpExperiment
from lab.lessons import Control, resolve
from lab.runs.recording import read_recording
from lab.sim import MujocoPlant
from lab.spec.config import ConfigError
from lab.systems import Acrobot


def baseline(**overrides) -> tuple[SwingUpExperiment, EnergySwingUp]:
    config = resolve("acrobot-reward-design").experiment_config({"algorithm.name": "energy_swing_up", **overrides})
    exp = SwingUpExperiment(config)
    return exp, exp.controller(next(exp.iterates()))


def test_energy_is_that_of_the_rests_and_changes_by_the_elbow_work():
    p = Acrobot()
    assert p.energy(p.upright)[0] == pytest.approx(19.6) == p.upright_energy  # (m₁lc₁ + m₂(l₁ + lc₂)) g
    assert p.energy(np.zeros(4))[0] == pytest.approx(-19.6)
    fine = Acrobot(dt=1e-3, substeps=1)
    x = np.array([[0.4, -0.3, 1.0, -2.0]])
    for tau, expected_change in ((0.0, None), (0.7, "work")):
        xs = [x]
        for _ in range(1000):
            xs.append(fine.step(xs[-1], np.array([[tau]])))
        xs = np.concatenate(xs)
        E = fine.energy(xs)
        work = tau * np.trapezoid(xs[:, 3], dx=fine.dt)  # ∫ τ θ̇₂ dt, the only power into the system
        assert abs(E[-1] - E[0] - work) < 1e-6 * abs(E).max(), (tau, E[-1] - E[0], work)
        assert expected_change is None or abs(work) > 0.1  # the check has something to measure


def test_partial_feedback_linearization_gives_the_commanded_elbow_acceleration(rng):
    exp, pi = baseline()
    x = rng.uniform(exp.system.x_low, exp.system.x_high, (200, 4)) * [1, 1, 0.3, 0.3]
    v = rng.uniform(-20, 20, 200)
    tau = pi.pfl_torque(x, v)
    np.testing.assert_allclose(exp.system.dynamics(x, tau[:, None])[:, 3], v, rtol=1e-9, atol=1e-9)


def test_the_catching_gain_is_the_discrete_lqr_of_the_sampled_linearization():
    exp, pi = baseline()
    A, B = sampled_linearization(exp.system)
    K, _, _ = lqr.dlqr(A, B, np.diag([10.0, 10.0, 1.0, 1.0]), np.eye(1))
    np.testing.assert_allclose(pi.K, K, rtol=1e-10)
    assert np.abs(np.linalg.eigvals(A - B @ K)).max() < 1


def test_the_baseline_swings_up_and_balances_the_mujoco_acrobot():
    """From hanging at rest, with the lesson's defaults (|τ| ≤ 10 N m at the plant's 5 Hz): the tip is above the
    line within 3 s, the LQR holds it from then on, and after 100 s it stands upright to 1e-6."""
    exp, pi = baseline()
    sim = MujocoPlant(exp.system)
    sim.set_input_limits(exp.system.u_low, exp.system.u_high)
    sim.set_state(np.zeros(4))
    xs, us = [sim.state()], []
    for _ in range(500):
        us.append(pi(xs[-1][None])[0])
        xs.append(sim.step(us[-1]))
    xs, t = np.array(xs), np.arange(501) * exp.system.dt
    above = exp.system.tip_height(xs) > 1
    catching = pi.catching(xs)
    assert t[np.argmax(above)] < 3.0
    assert catching[t >= 3.0].all()  # caught for good
    assert np.abs(pi.deviation(xs[-1])).max() < 1e-6
    assert np.abs(us).max() == pytest.approx(10.0)  # it uses the whole motor: MuJoCo's range was raised


def test_the_baseline_catches_the_acrobot_from_perturbed_starts_too(rng):
    exp, pi = baseline()
    x = np.column_stack([rng.uniform(-0.3, 0.3, (16, 2)), np.zeros((16, 2))])
    for _ in range(500):
        x = exp.system.step(x, pi(x))
    assert np.abs(pi.deviation(x)).max(axis=1).max() < 1e-3


def test_with_the_learners_motor_it_touches_the_line_but_cannot_hold_it(tmp_path):
    """|τ| ≤ 1 N m (the reference's): the energy law still pumps the tip above the line, about 17 % of the
    time as the learned policies do, but the LQR never keeps it, since its catch region is a hundredth of a
    radian wide (test_acrobot)."""
    from lab.runs.runner import run_lesson

    lesson = resolve("acrobot-reward-design")
    config = lesson.experiment_config({"algorithm.name": "energy_swing_up", "swing_up.max_torque": 1.0})
    s = run_lesson(lesson.id, config, tmp_path, show_progress=False).summary
    assert s["above_the_line"]["first_above_s"] is not None and 0.05 < s["above_the_line"]["time_above_fraction"] < 0.5
    assert s["swing_up"]["caught_at_s"] is None and not s["swing_up"]["balanced"]
    assert s["swing_up"]["max_abs_torque"] == pytest.approx(1.0)


def test_cli_runs_the_baseline_and_writes_its_contract(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "lab", "run", "acrobot-reward-design", "--set",
                           "algorithm.name=energy_swing_up", "--out", str(out)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["algorithm"] == "energy_swing_up" and s["iterations"] == 1
    assert s["swing_up"]["balanced"] and s["swing_up"]["caught_at_s"] <= 3.0
    assert s["above_the_line"]["time_above_fraction"] > 0.9
    params = np.load(out / "params.npz")
    _, pi = baseline()
    np.testing.assert_allclose(params["K"], pi.K)
    assert float(params["max_torque"]) == 10.0
    data = read_recording(out / "run.rrd")
    assert "/surfaces/energy" in data and "/surfaces/policy" in data and "/lqr/K" in data
    acting = np.concatenate([b.column("Scalars:scalars").flatten().to_numpy() for b in data["/rollout/signals/lqr_acting"]])
    assert len(acting) == 500 and acting.mean() == pytest.approx(s["swing_up"]["lqr_share"])


def test_bad_baseline_input_is_refused_with_the_field_named():
    with pytest.raises(ConfigError, match="algorithm.name: energy_swing_up runs on acrobot"):
        resolve("pendulum-fuzzy-q-iteration").experiment_config({"algorithm.name": "energy_swing_up"})
    with pytest.raises(ConfigError, match="swing_up.max_torque"):
        resolve("acrobot-reward-design").experiment_config({"swing_up.max_torque": 0})
    with pytest.raises(ValueError, match="options must be some of"):
        Control(key="algorithm.name", options=["fuzzy_q_iteration", "spong"])
