"""PID on the DC-motor pendulum (lab/algorithms/pid.py, lab/experiments/pid.py): the integrator removes the
steady-state error a P controller leaves under a load (that error as the linear closed form says), anti-windup
shortens the overshoot after saturation, python-control's transfer function and margins against the plant's
parameters, and the simulated PID against the linear response where the limit is not reached."""

import numpy as np
import pytest

from lab.algorithms import pid
from lab.experiments import make_experiment
from lab.lessons import resolve
from lab.systems import PLANTS

LESSON = "pid-tuning"


def experiment(**overrides):
    return make_experiment(resolve(LESSON).experiment_config({f"pid.{k}": v for k, v in overrides.items()}))


def test_pi_removes_the_steady_state_error_p_leaves_under_a_constant_load():
    """P's error is the linear closed form r − G(0)(K_p r + d)/(1 + G(0) K_p) to 2 % (sin φ ≈ φ at 0.2 rad);
    PI's is nothing."""
    r, d, kp = 0.2, 0.5, 3.0
    e = experiment(setpoint=r, disturbance=d, kp=kp, ki=4.0, kd=0.2, duration_s=20.0)
    p = PLANTS["pendulum"]()
    G0 = (p.K / p.R) / (p.m * p.g * p.l)
    closed_form = r - G0 * (kp * r + d) / (1 + G0 * kp)
    P, PI = e.figures(0), e.figures(1)
    assert P["steady_state_error"] == pytest.approx(closed_form, rel=0.02) and closed_form > 0.04
    assert abs(PI["steady_state_error"]) < 1e-4
    assert P["saturated_s"] == PI["saturated_s"] == 0  # linear territory: the limit played no part


@pytest.mark.parametrize("anti_windup", ["back_calculation", "clamp"])
def test_anti_windup_shortens_the_overshoot_after_saturation(anti_windup):
    e = experiment(anti_windup=anti_windup)  # the lesson's step: the motor saturates at the start
    names = [row[0] for row in e.rows]
    guarded, plain = e.figures(names.index("PID")), e.figures(names.index("PID, no anti-windup"))
    assert guarded["saturated_s"] > 0 and plain["saturated_s"] > guarded["saturated_s"]  # both saturate
    assert guarded["overshoot_pct"] < 0.8 * plain["overshoot_pct"]
    assert guarded["settling_time_s"] is not None


def test_without_saturation_the_three_anti_windups_are_one_controller():
    e = experiment(setpoint=0.05)
    r = pid.simulate(e.system.step, e.measure, pid.Gains(np.full(3, 8.0), np.full(3, 40.0), np.full(3, 0.4),
                                                           ("back_calculation", "clamp", "none")),
                     [np.pi, 0.0], 0.05, 400, e.system.dt, -3.0, 3.0)
    assert np.abs(r.u).max() < 3
    np.testing.assert_array_equal(r.y[0], r.y[2])
    np.testing.assert_array_equal(r.y[1], r.y[2])


def test_python_controls_plant_and_margins_match_the_parameters():
    """G(s) = K/(RJ) / (s² + (b + K²/R)/J s + mgl/J); the PID loop's phase margin from |L(jω_c)| = 1 by hand."""
    e = experiment()
    a, p = e.analysis, PLANTS["pendulum"]()
    np.testing.assert_allclose(a["num"], [p.K / (p.R * p.J)], rtol=1e-12)
    np.testing.assert_allclose(a["den"], [1.0, (p.b + p.K**2 / p.R) / p.J, p.m * p.g * p.l / p.J], rtol=1e-12)
    c = e.config.pid
    w = np.logspace(0, 3, 200_001)
    s = 1j * w
    L = (c.kp + c.ki / s + c.kd * s / (c.derivative_filter * s + 1)) * a["num"][0] / np.polyval(a["den"], s)
    crossing = np.argmin(np.abs(np.abs(L) - 1))
    row = a["rows"][2]
    assert row["crossover_rad_s"] == pytest.approx(w[crossing], rel=1e-3)
    assert row["phase_margin_deg"] == pytest.approx(180 + np.degrees(np.angle(L[crossing])), abs=0.05)
    assert a["rows"][1]["phase_margin_deg"] < 0  # the lesson's PI is linearly unstable


def test_the_simulated_pid_follows_the_linear_response_below_the_limit():
    e = experiment(setpoint=0.05)
    linear = e.analysis["rows"][2]["linear_y"]
    assert np.abs(e.response.u[2]).max() < 3
    assert np.abs(e.response.y[2] - linear).max() < 0.05 * 0.05  # within 5 % of the step (a 5-ms sampled PID)


def test_step_metrics_of_a_known_response():
    t = np.linspace(0, 10, 10_001)
    zeta, wn = 0.5, 2.0  # the second-order step: overshoot exp(−πζ/√(1 − ζ²)), settling 2 % ≈ 4/(ζω_n)
    wd = wn * np.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    m = pid.step_metrics(t, y, 1.0)
    assert m["overshoot_pct"] == pytest.approx(100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2)), rel=1e-4)
    assert 3.0 < m["settling_time_s"] < 4.5 and abs(m["steady_state_error"]) < 1e-3


def test_the_lesson_writes_the_pid_block(tmp_path):
    from lab.runs.runner import run_lesson

    summary = run_lesson(LESSON, resolve(LESSON).experiment_config(), tmp_path, show_progress=False).summary
    rows = {r["controller"]: r for r in summary["pid"]["rows"]}
    assert list(rows) == ["P", "PI", "PID", "PID, no anti-windup"]
    assert rows["PI"]["settling_time_s"] is None and rows["PID"]["settling_time_s"] == pytest.approx(0.8, abs=0.02)
    assert rows["PID"]["overshoot_pct"] < rows["PID, no anti-windup"]["overshoot_pct"]
    assert summary["pid"]["plant_tf"]["den"][0] == 1.0 and len(summary["history"]) == 4


CART = "pid-cart-position"


def cart(**overrides):
    return make_experiment(resolve(CART).experiment_config({f"pid.{k}": v for k, v in overrides.items()}))


def test_on_the_cart_pd_leaves_d_over_kp_under_a_load_and_pid_removes_it():
    """m ẍ = F − … with a load d: PD holds x = r + d/K_p (the force K_p e must cancel d); the integral removes it."""
    e = cart(disturbance=3.0, duration_s=10.0)
    pd = cart(disturbance=3.0, duration_s=10.0, ki=0.0)
    assert pd.figures(2)["steady_state_error"] == pytest.approx(-3.0 / 25.0, rel=1e-3)
    assert abs(e.figures(2)["steady_state_error"]) < 1e-3


def test_on_the_cart_p_alone_has_no_phase_margin_and_pid_damps_it():
    e = cart()
    a = e.analysis
    assert a["num"] == [1.0] and a["den"] == [1.0, 0.0, 0.0]  # 1/(m s²), m = 1 kg
    rows = {r["controller"]: r for r in a["rows"]}
    assert abs(rows["P"]["phase_margin_deg"]) < 1e-6  # the phase of 1/s² is −180° everywhere
    assert rows["PID"]["phase_margin_deg"] > 60 and e.figures(2)["settling_time_s"] < 3.0
    assert e.figures(0)["settling_time_s"] is None


def test_on_the_cart_anti_windup_shortens_the_overshoot_after_the_10_newton_limit():
    e = cart()
    names = [row[0] for row in e.rows]
    guarded, plain = e.figures(names.index("PID")), e.figures(names.index("PID, no anti-windup"))
    assert guarded["saturated_s"] > 0 and guarded["overshoot_pct"] < 0.8 * plain["overshoot_pct"]


def test_the_carts_mjcf_is_its_numpy_model():
    from lab.sim import MujocoPlant

    p = PLANTS["cart"]()
    sim, x = MujocoPlant(p), np.array([[0.3, -0.5]])
    sim.set_state(x[0])
    for F in (10.0, -4.0, 2.5, 12.0):  # 12 N is clipped to 10 by both
        x = p.step(x, np.array([[F]]))
        np.testing.assert_allclose(sim.step([F]), x[0], atol=1e-12)
