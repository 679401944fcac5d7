"""The DC-motor pendulum: numpy model vs MuJoCo, wrapping, saturation, reward, linearization."""

import numpy as np
import pytest

from lab.sim import MujocoPlant
from lab.systems import Pendulum
from lab.systems.integrators import wrap_angle

# Both integrate with RK4 at Ts = 0.005 s, so they agree to round-off; the stated tolerance
# over a 2 s rollout is 1e-6 rad and 1e-5 rad/s (what we see is ~1e-8).
ANGLE_TOL, SPEED_TOL = 1e-6, 1e-5


@pytest.mark.parametrize("x0", [[-np.pi, 0.0], [0.0, 0.0], [0.3, -2.0], [1.0, -5.0], [-2.0, 10.0]])
def test_numpy_and_mujoco_agree_over_two_seconds(x0):
    p = Pendulum()
    sim = MujocoPlant(p)
    sim.set_state(x0)
    rng = np.random.default_rng(7)
    inputs = np.repeat(rng.uniform(-3, 3, size=20), 20)  # 400 steps = 2 s, piecewise constant per 0.1 s
    x = np.array([x0], float)
    for u in inputs:
        x = p.step(x, np.array([[u]]))
        xs = sim.step([u])
        assert abs(x[0, 1]) < p.max_speed, "the comparison assumes no speed saturation"
        assert abs(wrap_angle(x[0, 0] - xs[0])) < ANGLE_TOL
        assert abs(x[0, 1] - xs[1]) < SPEED_TOL
    assert sim.time == pytest.approx(2.0)


def test_mujoco_model_has_the_reference_parameters():
    sim = MujocoPlant(Pendulum(), 0.005)
    m = sim.model
    body = sim.data.body("pole")
    hinge = m.joint("hinge")
    J = m.body_inertia[body.id][1] + m.body_mass[body.id] * m.body_ipos[body.id][2] ** 2
    assert J == pytest.approx(1.91e-4, rel=1e-6)
    assert m.dof_damping[hinge.dofadr[0]] == pytest.approx(3e-6 + 0.0536**2 / 9.5, rel=1e-6)
    assert m.actuator("motor").gear[0] == pytest.approx(0.0536 / 9.5, rel=1e-6)
    assert m.opt.timestep == 0.005


def test_angle_wraps_to_minus_pi_pi():
    p = Pendulum()
    x = p.wrap(np.array([[np.pi + 0.1, 0.0], [-np.pi - 0.1, 0.0], [np.pi, 0.0], [7.0, 0.0]]))
    np.testing.assert_allclose(x[:, 0], [-np.pi + 0.1, np.pi - 0.1, -np.pi, 7.0 - 2 * np.pi])
    assert np.all((x[:, 0] >= -np.pi) & (x[:, 0] < np.pi))


def test_speed_saturates_at_15_pi():
    p = Pendulum()
    x = p.step(np.array([[0.0, 15 * np.pi], [0.0, -15 * np.pi]]), np.array([[3.0], [-3.0]]))
    np.testing.assert_allclose(np.abs(x[:, 1]), 15 * np.pi)


def test_input_is_clipped_to_the_voltage_limit():
    p = Pendulum()
    x = np.array([[0.5, 1.0]])
    np.testing.assert_array_equal(p.step(x, np.array([[10.0]])), p.step(x, np.array([[3.0]])))


def test_quadratic_reward_formula():
    rho = Pendulum().reward("quadratic")
    x = np.array([[-np.pi, 0.0], [0.2, -3.0]])
    u = np.array([[1.0], [-3.0]])
    np.testing.assert_allclose(rho(x, u, x), [-5 * np.pi**2 - 1, -(5 * 0.04 + 0.1 * 9) - 9])


def test_linearize_matches_finite_differences():
    p = Pendulum()
    A, B = p.linearize()
    eps = 1e-6
    f0 = p.dynamics(np.zeros((1, 2)), np.zeros((1, 1)))[0]
    A_fd = np.column_stack([(p.dynamics(eps * np.eye(2)[[i]], np.zeros((1, 1)))[0] - f0) / eps for i in range(2)])
    B_fd = ((p.dynamics(np.zeros((1, 2)), np.array([[eps]]))[0] - f0) / eps)[:, None]
    np.testing.assert_allclose(A, A_fd, rtol=1e-4)
    np.testing.assert_allclose(B, B_fd, rtol=1e-6)
    assert A[1, 0] > 0  # upright is unstable


def test_the_motor_alone_cannot_hold_the_pendulum_horizontal():
    """Why it must swing: max torque K/R·3 V < m g l (the weight's torque at 90°)."""
    p = Pendulum()
    assert p.K / p.R * p.max_voltage < p.m * p.g * p.l
