"""What every registered plant promises (lab/systems/base.py), checked over the plant registry.

A new plant registered in lab/systems/__init__.py is checked here without a test file of its own:
names and units, a state box, bounded and clipped inputs, finite steps that keep wrapped angles in
[−π, π), `step_one` equal to `step`, rewards that are costs (≤ 0) where they are quadratic,
`linearize` against central differences of `step`, and the MuJoCo model against the numpy one.
"""

import numpy as np
import pytest

from lab.sim import MujocoPlant
from lab.systems import PLANTS, TargetFunction

CONTROLLED = [name for name, cls in PLANTS.items() if not issubclass(cls, TargetFunction)]


@pytest.fixture(params=CONTROLLED)
def plant(request):
    return PLANTS[request.param]()


def samples(plant, rng, n: int = 64) -> tuple[np.ndarray, np.ndarray]:
    x = rng.uniform(plant.x_low, plant.x_high, (n, len(plant.state_names)))
    if plant.u_low is None:
        u = rng.uniform(-1, 1, (n, len(plant.input_names)))
    else:
        u = rng.uniform(plant.u_low, plant.u_high, (n, len(plant.input_names)))
    return x, u


def test_names_units_and_bounds_are_declared(plant):
    n, m = len(plant.state_names), len(plant.input_names)
    assert PLANTS[plant.name] is type(plant)
    assert len(plant.state_units) == n and len(plant.input_units) == m and n >= 1 and m >= 1
    assert plant.x_low.shape == plant.x_high.shape == (n,) and np.all(plant.x_low < plant.x_high)
    assert np.all(np.isfinite(plant.x_low)) and np.all(np.isfinite(plant.x_high))
    assert plant.upright.shape == (n,) and plant.u_eq.shape == (m,) and plant.dt > 0
    assert (plant.u_low is None) == (plant.u_high is None)
    if plant.u_low is not None:
        assert np.all(plant.u_low <= plant.u_eq) and np.all(plant.u_eq <= plant.u_high)
    assert all(0 <= i < n for i in plant.roa_axes) and len(set(plant.roa_axes)) == 2 or n < 2
    assert plant.rewards and all(isinstance(r, str) for r in plant.rewards)


def test_steps_are_finite_keep_angles_wrapped_and_clip_the_input(plant, rng):
    x, u = samples(plant, rng)
    x_next = plant.step(x, u)
    assert x_next.shape == x.shape and np.all(np.isfinite(x_next))
    for i, unit in enumerate(plant.state_units):
        if unit == "rad" and not plant.linear:
            assert np.all((-np.pi <= x_next[:, i]) & (x_next[:, i] < np.pi + 1e-12))
    if plant.u_low is not None:
        beyond = np.where(u > plant.u_eq, u + 10 * (plant.u_high - plant.u_low), u - 10 * (plant.u_high - plant.u_low))
        np.testing.assert_array_equal(plant.step(x, beyond), plant.step(x, np.clip(beyond, plant.u_low, plant.u_high)))


def test_step_one_equals_step(plant, rng):
    if len(plant.input_names) != 1:
        pytest.skip("step_one takes a scalar input")
    x, u = samples(plant, rng, 8)
    for xi, ui in zip(x, u[:, 0]):
        np.testing.assert_allclose(plant.step_one(tuple(xi), float(ui)), plant.step(xi[None], np.array([[ui]]))[0],
                                   rtol=1e-12, atol=1e-12)


def test_quadratic_rewards_are_costs_and_zero_at_the_equilibrium(plant, rng):
    if "quadratic" not in plant.rewards:
        pytest.skip(f"{plant.name} has no quadratic reward")
    x, u = samples(plant, rng)
    rho = plant.reward("quadratic", q=np.ones(len(plant.state_names)), r=1.0)
    r = rho(x, u, plant.step(x, u))
    assert r.shape == (len(x),) and np.all(r <= 0)
    eq = plant.upright[None]
    assert rho(eq, plant.u_eq[None], plant.step(eq, plant.u_eq[None]))[0] == pytest.approx(0, abs=1e-12)
    with pytest.raises(ValueError, match="allowed"):
        plant.reward("no-such-reward", q=np.ones(len(plant.state_names)), r=1.0)


def test_linearize_agrees_with_central_differences_of_step(plant):
    """The discrete Jacobians of one step at the equilibrium: from `linearize` (continuous plants: the
    zero-order hold of (A, B)) and by central differences of `step` (h = 1e-6)."""
    if not plant.linearizable:
        pytest.skip(f"{plant.name} has no linear model")
    from lab.systems.linear import zero_order_hold

    A, B = plant.linearize(plant.upright, plant.u_eq)
    A_d, B_d = (A, B) if plant.linear else zero_order_hold(A, B, plant.dt)
    x0, u0, h = plant.upright, plant.u_eq, 1e-6
    angles = [i for i, unit in enumerate(plant.state_units) if unit == "rad" and not plant.linear]
    f = lambda x, u: plant.step(x[None], u[None])[0]  # noqa: E731

    def diff(a, b):  # angles wrapped: the acrobot's upright θ₁ = π sits on the wrap
        d = a - b
        d[angles] = (d[angles] + np.pi) % (2 * np.pi) - np.pi
        return d / (2 * h)

    A_fd = np.column_stack([diff(f(x0 + e, u0), f(x0 - e, u0)) for e in np.eye(len(x0)) * h])
    B_fd = np.column_stack([diff(f(x0, u0 + e), f(x0, u0 - e)) for e in np.eye(len(u0)) * h])
    # RK4 of one step differs from exp(A dt) by O(dt⁵) per step; the tolerance is relative to the largest entry.
    np.testing.assert_allclose(A_d, A_fd, atol=1e-4 * max(1.0, np.abs(A_d).max()))
    np.testing.assert_allclose(B_d, B_fd, atol=1e-4 * max(1e-3, np.abs(B_d).max()))


def test_the_mujoco_model_steps_like_the_numpy_model(plant, rng):
    """One sampling period from 20 random states near the equilibrium, inputs around u_eq, in both simulators."""
    if plant.mujoco is None:
        pytest.skip(f"{plant.name} has no MuJoCo model")
    sim = MujocoPlant(plant)
    width = plant.x_high - plant.x_low
    if not plant.mujoco_steps:  # a scene of the numpy model's states: its free response to the model's 3 digits
        for _ in range(20):
            x = plant.upright + 0.05 * width * rng.uniform(-1, 1, len(width))
            sim.set_state(x)
            np.testing.assert_allclose(sim.step(plant.u_eq), plant.step(x[None], plant.u_eq[None])[0], atol=1e-3)
        return
    span = 0.05 * (plant.u_high - plant.u_low)
    for _ in range(20):
        x = plant.upright + 0.05 * width * rng.uniform(-1, 1, len(width))
        u = plant.u_eq + span * rng.uniform(-1, 1, len(span))
        sim.set_state(x)
        d = sim.step(u) - plant.step(x[None], u[None])[0]
        for i, unit in enumerate(plant.state_units):
            if unit == "rad":
                d[i] = (d[i] + np.pi) % (2 * np.pi) - np.pi
        np.testing.assert_allclose(d, 0, atol=1e-8)
