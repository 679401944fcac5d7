"""What the rest of the lab relies on in a plant, declared once with its defaults.

A plant is a batch-vectorized numpy model (the planning model): rows of states `x` (N, n) and
inputs `u` (N, m). Every optional feature is a declared attribute with a default here, so no
caller has to probe for it; a plant overrides what it has.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Binding:
    """How a plant's state vector maps to the named joints and actuators of its MJCF (lab/assets/mjcf/NAME.xml)."""

    positions: tuple[str, ...]  # joints whose qpos are the first state entries
    velocities: tuple[str, ...]  # joints whose qvel follow
    actuators: tuple[str, ...]  # one per input
    angles: tuple[str, ...] = ()  # joints whose angle is wrapped to [-pi, pi)
    order: tuple[int, ...] | None = None  # the state entries of (qpos…, qvel…), if the plant orders them otherwise

    def to_joints(self, x: np.ndarray) -> np.ndarray:
        """The plant's state in the MJCF's order: the positions, then the velocities."""
        return x if self.order is None else x[list(self.order)]

    def from_joints(self, q: np.ndarray) -> np.ndarray:
        """(qpos…, qvel…) in the plant's order."""
        if self.order is None:
            return q
        x = np.empty_like(q)
        x[list(self.order)] = q
        return x


@dataclass(frozen=True)
class Shape:
    """A part of a plant's recorded drawing: line strips, points or boxes, static in its entity's frame."""

    entity: str  # under rollout/plant/; under the drawing's `body`, it moves with the body
    kind: str  # "strips" (data: the strips), "points" (the positions) or "boxes" (data: mins, sizes)
    data: tuple
    radius: float = 0.0


@dataclass(frozen=True)
class Drawing:
    """The plant moving along a rollout, as its recording draws it in 3-D on `sim_time` (lab/runs/recording.py):
    static shapes, the body's pose at each sample (a rotation or a translation), the path it leaves and the eye
    of the viewer's 3-D view (position, look-at)."""

    body: str  # the moving frame's entity, under rollout/plant/
    shapes: tuple[Shape, ...]
    eye: tuple[tuple[float, float, float], tuple[float, float, float]]
    path: np.ndarray  # (T, 3) in the world frame
    path_radius: float
    quaternions: np.ndarray | None = None  # (T, 4), x y z w
    translations: np.ndarray | None = None  # (T, 3)


class Plant:
    """A discrete-time plant x_{k+1} = f̄(x_k, u_k) with its sampling time, bounds, names and named rewards.

    Required: `name`, `state_names`, `input_names`, `dt`, `x_low`, `x_high` (the state box the lab samples
    and draws), `step(x, u)` and `reward(kind, q, r)`. Everything below has a default.
    """

    name: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    dt: float

    rewards: tuple[str, ...] = ("quadratic",)  # the named rewards `reward` accepts
    linear = False  # x_{k+1} = A x_k + B u_k exactly (the LQR learners' plants)
    linearizable = False  # `linearize` gives the Jacobians at `upright`
    mujoco: Binding | None = None  # the MJCF's joints and actuators, for plants the page animates
    mujoco_steps = True  # MuJoCo's physics is the numpy model's (else the MJCF only shows the numpy model's states)
    roa_axes: tuple[int, int] = (0, 1)  # the two states of the maps and region-of-attraction slices
    roa_half_width: tuple[float, float] | None = None  # slice around `upright` (None = the whole state box)
    scene_scale = 10.0  # MuJoCo model units per scene unit
    scene_follow: str | None = None  # a body the page keeps in view (a cart on its track)
    compiled_step: str | None = None  # the step lab/compiled has for it ("pendulum", "acrobot"): see compiled_params
    rollouts = True  # a rollout of states and inputs against t (a target function has none)
    recording_eye: tuple | None = None  # the eye of its `drawing` in the viewer (position, look-at); None: none

    def drawing(self, x: np.ndarray) -> Drawing | None:
        """How a recording draws the plant along the states `x` (T, n) of a rollout; None: it draws none (the page
        animates the MuJoCo model instead)."""
        return None

    def compiled_params(self) -> tuple[float, ...]:
        """The constants of the compiled step (`compiled_step`), in the order its kernel reads them."""
        return ()

    @property
    def held(self) -> tuple["Plant", int]:
        """(the plant that steps, the steps of it per input): (self, 1); a `Held` plant says otherwise."""
        return self, 1

    def stabilizing_discount(self, q: float = 1.0, r: float = 1.0) -> float | None:
        """The γ below which the discounted-optimal LQR gain stops stabilizing the plant, where the lab knows it in
        closed form (the scalar plant); None otherwise."""
        return None

    @property
    def x_low(self) -> np.ndarray:
        """The state box's lower corner (a plant may declare it as a class attribute)."""
        raise NotImplementedError

    @property
    def x_high(self) -> np.ndarray:
        """The state box's upper corner."""
        raise NotImplementedError

    @property
    def u_low(self) -> np.ndarray | None:
        """Input bounds (the plant clips to them); None = unbounded."""
        return None

    @property
    def u_high(self) -> np.ndarray | None:
        """The inputs' upper bounds (with `u_low`); None = unbounded."""
        return None

    @property
    def state_units(self) -> tuple[str, ...]:
        """Each state's unit, in words ('rad' for an angle that wraps; '–' for none)."""
        return ("–",) * len(self.state_names)

    @property
    def input_units(self) -> tuple[str, ...]:
        """Each input's unit ('V', 'N', 'N m', …)."""
        return ("–",) * len(self.input_names)

    @property
    def upright(self) -> np.ndarray:
        """The equilibrium the regulators hold and the maps are sliced through (default: the origin)."""
        return np.zeros(len(self.state_names))

    @property
    def u_eq(self) -> np.ndarray:
        """The input that holds `upright` (a quadrotor's hover thrust; 0 by default)."""
        return np.zeros(len(self.input_names))

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x_{k+1} of each row of x under the input row of u, held for one sample `dt` (batched: (N, n) and (N, m))."""
        raise NotImplementedError

    def step_one(self, x, u: float) -> tuple[float, ...]:
        """`step` for one state and a scalar input in plain floats (online learners' inner loop); plants with a
        hand-written float version override it."""
        return tuple(float(v) for v in self.step(np.array([x], float), np.array([[u]], float))[0])

    def linearize(self, x0=None, u0=None) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) at `upright`: the continuous Jacobians of a nonlinear plant (`linearizable`), the discrete matrices
        of a linear one (`linear`)."""
        raise NotImplementedError(f"{self.name} has no linear model")

    def reward(self, kind: str, q=(), r=1.0) -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
        """The named reward ρ(x, u, x_next), batched over rows; q and r weigh the quadratic one."""
        raise NotImplementedError

    def summary_of(self, t: np.ndarray, x: np.ndarray) -> dict:
        """Extra summary entries about a rollout: times t (T+1,), states x (T+1, n) (the acrobot: time above the line)."""
        return {}


class TargetFunction:
    """A function f(x) on a box, the target of the function-approximation lesson (not a plant to control)."""

    name: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...] = ()
    x_low: np.ndarray
    x_high: np.ndarray
    rewards: tuple[str, ...] = ()
    linear = linearizable = False
    mujoco: Binding | None = None
    u_low: np.ndarray | None = None
    u_high: np.ndarray | None = None
    state_units: tuple[str, ...] = ("–", "–")
    rollouts = False  # nothing to roll out: the lesson fits f, it controls nothing
    compiled_step: str | None = None
    recording_eye: tuple | None = None  # no plant to draw

    def __call__(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def validation_grid(self, n: int) -> np.ndarray:
        """An n-per-axis grid over the box where the fits are judged, (n^d, d)."""
        raise NotImplementedError
