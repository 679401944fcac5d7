"""Experiment configuration: the one source of parameter names, bounds, defaults and help texts.

The CLI's `--set` keys are the dotted paths of these fields; the page builds its sliders
and tooltips from the same `Field(description=..., ge=..., le=...)` declarations.
"""

import contextlib
import difflib
import json
import math
from typing import Annotated, Any, Literal, get_args, get_origin

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from lab.approximators import BASES, REGRESSORS
from lab.common.text import cut
from lab.spec.registry import ALGORITHMS, Algorithm
from lab.systems import PLANTS

MAX_GRID_POINTS = 250_000
MAX_WEIGHT = 1e6

Weight = Annotated[float, Field(ge=0, le=MAX_WEIGHT)]
Gain = Annotated[float, Field(ge=-1e4, le=1e4)]


def one_of(registry, what: str, value: str) -> str:
    """`value` if it names an entry of `registry` (read when validating, so entries registered later count)."""
    if value not in registry:
        close = difflib.get_close_matches(value, list(registry), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"unknown {what}{hint}; allowed: {', '.join(registry)} (got {value!r})")
    return value


def approximator_types() -> dict:
    """The names `approximator.type` takes: the linear bases and the nonlinear regressors."""
    return {**BASES, **REGRESSORS}


_read: set[tuple[type, str]] | None = None  # while `reads()` is active: (section class, field) of every read


class Strict(BaseModel):
    """No unknown keys, no NaN or ±inf anywhere (lists included), no silent coercion (true is not 1, "3" is not 3)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, strict=True, allow_inf_nan=False)

    def __getattribute__(self, name: str):
        if _read is not None and name[:1] != "_" and name in type(self).__pydantic_fields__:
            _read.add((type(self), name))
        return super().__getattribute__(name)


@contextlib.contextmanager
def reads():
    """The dotted keys of the settings read while the block runs (a run's reads: what it applied). A `--set` key
    that its run never read did nothing in that lesson: the CLI says so."""
    global _read
    outer, _read = _read, set()
    keys: set[str] = set()
    try:
        yield keys
    finally:
        sections = {info.annotation: name + "." for name, info in ExperimentConfig.model_fields.items()
                    if isinstance(info.annotation, type) and issubclass(info.annotation, BaseModel)}
        keys |= {("" if cls is ExperimentConfig else sections.get(cls, "?.")) + field for cls, field in _read}
        _read = outer


class AlgorithmConfig(Strict):
    """`algorithm.*`: which algorithm runs and its stopping rule (tol, max_iter), with the options that several
    algorithms share."""
    name: str = Field(description="algorithm to run (lab/spec/registry.py)")
    tol: float = Field(1e-5, ge=0, le=1e6, description="stop when the algorithm's delta is at most this")
    max_iter: int = Field(1000, ge=1, le=1_000_000, description="stop after this many iterates")
    ridge: float = Field(1e-6, ge=0, le=1e3, description="ridge term λ of the least-squares fits (fitted Q-iteration)")
    compare: list[str] = Field(
        ["tabular", "interpolation", "rbf", "mlp", "llr"],
        min_length=1,
        description="approximators compared side by side (function_approximation)",
    )
    draws: int = Field(1, ge=1, le=100, description="random training sets each compared approximator is fitted on "
                       "(function_approximation): the median and range of their validation errors")

    @field_validator("name")
    @classmethod
    def _registered(cls, name):
        return one_of(ALGORITHMS, "algorithm", name)

    @field_validator("compare")
    @classmethod
    def _distinct(cls, compare):
        for kind in compare:
            one_of(approximator_types(), "approximator", kind)
        if len(set(compare)) != len(compare):
            raise ValueError(f"each approximator at most once, got {compare}")
        return compare


class ApproximatorConfig(Strict):
    """`approximator.*`: the basis of the Q-function (or the regressor of a fit), its grid and its own options."""
    type: str = Field("interpolation", description="basis of the Q-function (or of the fit)")
    grid: list[int] = Field(
        [41, 21], min_length=1, max_length=6,
        description="number of centers per state axis (at least 2 each); for tile coding, tiles per axis of each tiling"
    )
    tilings: int = Field(8, ge=1, le=64, description="offset tilings of tile coding")
    width: float = Field(1.0, gt=0, le=10, description="RBF width σ as a multiple of the grid spacing")
    normalized: bool = Field(True, description="RBFs divided by their sum (they sum to 1 at every x); false: plain "
                             "Gaussians")
    k: int = Field(5, ge=1, le=200, description="neighbours of local linear regression")
    hidden: int = Field(10, ge=1, le=200, description="tanh neurons of the MLP's hidden layer")
    epochs: int = Field(500, ge=1, le=100_000, description="MLP training epochs (Levenberg–Marquardt steps)")

    @field_validator("type")
    @classmethod
    def _registered(cls, kind):
        return one_of(approximator_types(), "approximator", kind)

    @field_validator("grid")
    @classmethod
    def _grid_points(cls, grid):
        if min(grid) < 2:
            raise ValueError(f"needs at least 2 points per axis, got {grid}")
        if math.prod(grid) > MAX_GRID_POINTS:
            raise ValueError(f"{grid} has {math.prod(grid)} points; at most {MAX_GRID_POINTS} are allowed")
        return grid


class RewardConfig(Strict):
    """`reward.*`: the plant's named reward and, for the quadratic one, its weights Q = diag(q) and R = r."""
    type: str = Field("quadratic", description="named reward of the plant")
    q: list[Weight] = Field([5.0, 0.1], description="diagonal of the state weight Q (quadratic reward), each in "
                            "[0, 1e6]")
    r: float = Field(1.0, ge=0, le=MAX_WEIGHT, description="input weight R (quadratic reward)")


class LQRConfig(Strict):
    """The LQR family: cost Σ γᵗ (xᵀQx + uᵀRu) with Q = diag(reward.q), R = reward.r · I, u = −Kx."""

    initial_gain: list[Gain] = Field(
        [], description="K₀ of policy iteration, row-major (inputs × states); empty = the zero gain")
    gain_scale: float = Field(1.0, ge=0, le=10, description="factor on the gain in the closed loop: u = −s K x")
    k: float | None = Field(None, ge=-10, le=10, description="a gain k of your own (one state, one input), "
                            "u = −k x, shown beside the optimal one")
    noise: float = Field(0.1, ge=0, le=100, description="exploration noise σ of the learners: u = −Kx + σ ε")
    samples_per_iter: int = Field(100, ge=1, le=100_000, description="measured transitions per learner iteration")
    state_scale: float = Field(1.0, gt=0, le=100, description="learners draw states uniformly from |x_i| ≤ this")
    actor_steps: int = Field(50, ge=1, le=10_000, description="HDP actor gradient steps per iteration")


class OnlineConfig(Strict):
    """Online learners: one iterate per episode (algorithm.max_iter = the number of episodes)."""

    episode_s: float = Field(3.0, gt=0, le=600, description="length of an episode, s")
    start: Literal["uniform", "fixed"] = Field(
        "uniform", description="episodes start uniformly over the state box, or at evaluation.initial_state")
    alpha: float = Field(0.3, gt=0, le=10, description="step size α of the first episode")
    alpha_decay: float = Field(0.995, gt=0, le=1, description="α_k = α · decay^k")
    epsilon: float = Field(1.0, ge=0, le=1, description="exploration rate ε of the first episode")
    epsilon_decay: float = Field(0.99, gt=0, le=1, description="ε_k = max(ε_min, ε · decay^k)")
    epsilon_min: float = Field(0.05, ge=0, le=1, description="floor of the exploration rate")
    replay: bool = Field(False, description="experience replay (Q-learning, SARSA): a mini-batch of old transitions "
                         "per step")
    replay_batch: int = Field(32, ge=1, le=4096, description="transitions replayed after each step")
    sigma: float = Field(0.5, gt=0, le=100, description="Gaussian exploration noise σ of the action "
                         "(actor-critic, REINFORCE)")
    alpha_critic: float = Field(1.0, gt=0, le=100, description="critic step size α_c (actor-critic)")
    alpha_actor: float = Field(0.02, gt=0, le=100, description="actor step size α_a (actor-critic)")
    decision_steps: int = Field(1, ge=1, le=100, description="plant samples each action is held for "
                                "(the learner's control period is this × Ts)")
    batch: int = Field(100, ge=2, le=100_000, description="episodes per REINFORCE gradient step")
    baseline: bool = Field(True, description="subtract the other episodes' mean return (REINFORCE)")


class SwingUpConfig(Strict):
    """The acrobot's energy-based swing-up with an LQR catch (lab/algorithms/energy_swing_up.py)."""

    max_torque: float = Field(10.0, gt=0, le=20, description="the baseline's motor: |τ| ≤ this, N m (the learners "
                              "have 1 N m)")
    k_p: float = Field(3.0, ge=0, le=200, description="elbow stiffness k_p of θ̈₂ = −k_p θ₂ − k_d θ̇₂, 1/s²")
    k_d: float = Field(2.0, ge=0, le=200, description="elbow damping k_d of θ̈₂ = −k_p θ₂ − k_d θ̇₂, 1/s")
    k_e: float = Field(2.0, ge=0, le=200, description="energy gain k_e of τ_e = −k_e (E − E_top) θ̇₂")
    catch: float = Field(1000.0, gt=0, le=1e6, description="the LQR acts where (x − x_up)ᵀ P (x − x_up) < this")
    q: list[Weight] = Field([10.0, 10.0, 1.0, 1.0], min_length=4, max_length=4,
                            description="diagonal of the catching LQR's Q")
    r: float = Field(1.0, gt=0, le=1e6, description="the catching LQR's R")


class EvaluationConfig(Strict):
    """`evaluation.*`: the greedy rollout a run is judged by (its start, its length, the goal box) and whether to
    compare with the exact Q*."""
    initial_state: list[float] = Field([-3.141592653589793, 0.0], description="start of the greedy rollout")
    duration_s: float = Field(3.0, gt=0, le=600, description="length of the greedy rollout, s")
    goal_center: list[float] = Field([0.0, 0.0], description="center of the goal region")
    goal_radius: list[Annotated[float, Field(ge=0)]] = Field([0.3, 3.0], description="half-widths of the goal box "
                                                             "around its center, each ≥ 0")
    hold_s: float = Field(0.5, ge=0, le=600, description="success = inside the goal for the whole last hold_s")
    reference: bool = Field(False, description="measure each snapshot against the exact Q* (fuzzy Q-iteration on "
                                               "401 × 201, computed once per problem and cached) and the theory's "
                                               "bounds")


class StudyConfig(Strict):
    """The curse-of-dimensionality study (lab/algorithms/grid_cost.py)."""

    points_per_axis: list[Annotated[int, Field(ge=2, le=401)]] = Field([3, 5, 9, 17, 33], min_length=1, max_length=8,
                                                                       description="grid points per state axis N")
    max_points: int = Field(100_000, ge=100, le=500_000, description="a grid of more than this many points N^d is "
                            "not built (only computed)")


class NetworkConfig(Strict):
    """The neural Q-learners: NFQ (lab/algorithms/nfq.py) and DQN (lab/algorithms/dqn.py)."""

    hidden: list[Annotated[int, Field(ge=1, le=256)]] = Field([64, 64], min_length=1, max_length=4,
                                                              description="units of each hidden layer")
    lr: float = Field(1e-3, gt=0, le=1, description="Adam's step size α")
    batch: int = Field(64, ge=1, le=4096, description="transitions per mini-batch")
    memory: int = Field(50_000, ge=100, le=1_000_000, description="replay memory, transitions (DQN)")
    learning_starts: int = Field(1000, ge=0, le=1_000_000, description="steps of acting before the first update "
                                 "(DQN)")
    target_every: int = Field(500, ge=1, le=1_000_000, description="steps between copies of the target network "
                              "(DQN)")
    epsilon_steps: int = Field(10_000, ge=1, le=10_000_000, description="ε falls linearly from online.epsilon to "
                               "online.epsilon_min over these steps (DQN)")
    epochs: int = Field(5, ge=1, le=1000, description="passes over every transition so far in each refit (NFQ)")
    hints: int = Field(1000, ge=0, le=100_000, description="hint-to-goal patterns in X⁺ with the target 0 (NFQ)")


class ComparisonConfig(Strict):
    """The wheeled pendulum's study: LQR, optSF and NFQ on one cost table (lab/experiments/wheeled.py)."""

    t_f: float = Field(2.0, gt=0, le=20, description="horizon of the cost table's J = x(t_f)ᵀSx(t_f) + ∫ xᵀQx + "
                       "Ru² dt, s")
    terminal: list[Weight] = Field([8.7, 8.7, 4.0, 3.0], min_length=4, max_length=4,
                                   description="diagonal of the terminal weight S")
    trajectories: int = Field(100, ge=1, le=2000, description="optimal trajectories optSF learns from")
    trajectory_s: float = Field(3.0, gt=0, le=20, description="horizon of each optimal trajectory, s")
    hidden: int = Field(20, ge=1, le=200, description="ReLU units of optSF's MLP")
    curve_seeds: int = Field(0, ge=0, le=20, description="NFQ's learning curve averaged over this many seeds (seed, "
                             "seed + 1, …), the source's Fig. 6; computed on the workers and kept on disk (0: off)")
    bvp_input_limit: bool = Field(False, description="optSF's optimal trajectories: u bounded by ±ū inside the "
                                  "boundary-value problem (Pontryagin's minimum principle); false: the unconstrained "
                                  "stationarity condition u* = −R⁻¹gᵀλ/2, as the source (the plant still saturates)")
    feedback_hold_ms: float = Field(0.0, ge=0, le=50, description="LQR's and optSF's feedback in the cost table: 0 "
                                    "evaluates it continuously (at every RK4 stage, as the source), else recomputed "
                                    "every this many ms and held (a sampled controller)")


class MPCConfig(Strict):
    """Linear MPC (lab/algorithms/mpc.py): the horizon, the terminal ingredient and the constraints."""

    horizon: int = Field(10, ge=1, le=100, description="prediction horizon N, steps")
    terminal: Literal["none", "lqr", "set"] = Field(
        "lqr", description="terminal ingredient: none, the LQR cost x_NᵀPx_N, or that cost and the terminal set "
                           "|x_N|∞ ≤ terminal_box")
    terminal_box: float = Field(0.1, gt=0, le=100, description="half-width of the box terminal set")
    lqr_after: int = Field(0, ge=0, le=100, description="N_c: the plan follows u = −Kx after this many free "
                           "steps (0, or the horizon and more: every input free)")
    u_max: float = Field(1.0, gt=0, le=100, description="input bound |u| ≤ this")
    x_max: float = Field(5.0, gt=0, le=1000, description="state bound |x_i| ≤ this")
    steps: int = Field(30, ge=1, le=1000, description="closed-loop steps simulated")


class RLMPCConfig(Strict):
    """MPC with a learned terminal value on a plant with a model to get wrong (lab/algorithms/rl_mpc.py)."""

    horizon: int = Field(10, ge=1, le=50, description="horizon N of the nominal MPC (the learner's first "
                         "controller; its terminal cost is the stage cost's xᵀQx, as do-mpc's example)")
    model_stiffness: float = Field(0.6, gt=0, le=10, description="the MPC's model: spring stiffness, × the true one")
    model_mass: float = Field(1.4, gt=0, le=10, description="the MPC's model: mass, × the true one")
    epsilon: float = Field(0.1, gt=0, le=10, description="the sparse reward's box: 0 if ‖x‖∞ ≤ ε, −1 otherwise")
    iterations: int = Field(10, ge=1, le=100, description="fits of V_θ (policy-iteration steps)")
    episodes: int = Field(50, ge=1, le=2000, description="closed-loop episodes per fit")
    episode_steps: int = Field(50, ge=2, le=1000, description="steps per episode")
    noise: float = Field(0.1, ge=0, le=10, description="exploration: standard deviation added to u")
    start_width: float = Field(1.0, gt=0, le=4, description="episodes start uniformly in [−w, w] in every state")
    trials: int = Field(20, ge=1, le=500, description="fixed starts every controller is scored from (mean return)")
    refit_all: bool = Field(True, description="fit V_θ to every episode so far (off: to the last fit's episodes "
                            "only, the plain policy iteration)")
    fidelity_points: int = Field(0, ge=0, le=12, description="the combined picture: RL + MPC and the nominal MPCs "
                                 "again on this many models from the true one to 1.25 × the lesson's model error (0: "
                                 "off)")
    relabel: int = Field(0, ge=0, le=8, description="hindsight relabeling: goals per transition drawn from the states "
                         "its episode reached later (0: off); V_θ(x, g) is then goal-conditioned, used at g = 0")


class NMPCConfig(Strict):
    """Nonlinear MPC (lab/algorithms/nmpc.py): CasADi's multiple shooting, IPOPT at every control period."""

    horizon: int = Field(10, ge=1, le=100, description="prediction horizon N, control periods")
    period: float = Field(0.05, ge=0.005, le=0.5, description="control period T_c (the input held), s; a multiple "
                          "of the plant's sampling time")
    terminal: Literal["none", "lqr"] = Field("lqr", description="terminal cost: none, or the LQR's x_NᵀPx_N (the "
                                              "DARE of the discretized model at the top)")
    duration_s: float = Field(4.0, gt=0, le=30, description="closed-loop time simulated, s")


class PIDConfig(Strict):
    """PID on the pendulum's angle around hanging down or the cart's position (lab/algorithms/pid.py): gains, limit
    handling, the step. Units: the input's (V, N) per the output's (rad, m)."""

    kp: float = Field(8.0, ge=0, le=1000, description="proportional gain K_p (input per output)")
    ki: float = Field(40.0, ge=0, le=10_000, description="integral gain K_i (input per output-second)")
    kd: float = Field(0.4, ge=0, le=100, description="derivative gain K_d (input per output per second)")
    derivative_filter: float = Field(0.01, gt=0, le=1, description="time constant τ_f of the derivative's filter, s")
    anti_windup: Literal["back_calculation", "clamp", "none"] = Field(
        "back_calculation", description="what the integrator does at the actuator's limit: back-calculation "
                                        "(T_t = K_p/K_i), clamping, or nothing (windup)")
    setpoint: float = Field(0.7, ge=-2, le=2, description="the step: the pendulum's angle from hanging down (rad) or "
                            "the cart's position (m)")
    disturbance: float = Field(0.0, ge=-10, le=10, description="a constant load added to the input from t = 0 "
                               "(V, N)")
    duration_s: float = Field(5.0, gt=0, le=60, description="length of the step response, s")


class ExperimentConfig(Strict):
    """A run's whole config, as a lesson's TOML and `--set` give it (the keys are the dotted field paths): the plant,
    the discount, the actions and the samples, then one section per part. Cross-field checks (the algorithm's
    needs, the sizes per state) come from the registries."""
    system: str = Field(description="plant (or target function), lab/systems")
    gamma: float = Field(0.98, ge=0, le=1, description="discount factor γ, in [0, 1) (up to 1 for the LQR family)")
    actions: list[float] = Field([-3, -1, 0, 1, 3], min_length=1, max_length=101, description="discrete actions")
    samples: int = Field(7500, ge=1, le=2_000_000, description="transitions (or training points) drawn at random")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="seed of every random draw")
    algorithm: AlgorithmConfig
    approximator: ApproximatorConfig = ApproximatorConfig()
    reward: RewardConfig = RewardConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
    lqr: LQRConfig = LQRConfig()
    online: OnlineConfig = OnlineConfig()
    swing_up: SwingUpConfig = SwingUpConfig()
    study: StudyConfig = StudyConfig()
    network: NetworkConfig = NetworkConfig()
    comparison: ComparisonConfig = ComparisonConfig()
    mpc: MPCConfig = MPCConfig()
    rl_mpc: RLMPCConfig = RLMPCConfig()
    pid: PIDConfig = PIDConfig()
    nmpc: NMPCConfig = NMPCConfig()

    @field_validator("system")
    @classmethod
    def _registered(cls, name):
        return one_of(PLANTS, "plant", name)

    @property
    def spec(self) -> Algorithm:
        """The algorithm's registry entry: its family, its needs, its default view."""
        return ALGORITHMS[self.algorithm.name]

    @property
    def is_lqr(self) -> bool:
        """The algorithm is of the LQR family (γ may be 1)."""
        return self.spec.family.name == "lqr"

    @property
    def is_online(self) -> bool:
        """The algorithm is an online learner (its iterates are episodes)."""
        return self.spec.family.name == "online"

    @model_validator(mode="after")
    def _fits_the_plant(self):
        """The checks that span fields, as the algorithm's registry entry declares them (lab/spec/registry.py)."""
        self.spec.validate(self, PLANTS[self.system]())
        return self


class ConfigError(ValueError):
    """A user error in a lesson file or a --set value: one line naming the field and what is allowed."""


CHOICES = {"system": lambda: list(PLANTS), "algorithm.name": lambda: list(ALGORITHMS),
           "approximator.type": lambda: list(approximator_types())}


def choices(key: str) -> list[str] | None:
    """The allowed values of a config key that takes one of a few names (a registry's or a Literal's), else None."""
    if key in CHOICES:
        return CHOICES[key]()
    annotation = field_paths()[key].annotation
    return list(get_args(annotation)) if get_origin(annotation) is Literal else None


def field_paths(model: type[BaseModel] = ExperimentConfig, prefix: str = "") -> dict[str, Any]:
    """Every settable dotted key, mapped to its pydantic FieldInfo."""
    out = {}
    for name, info in model.model_fields.items():
        key = prefix + name
        ann = info.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            out.update(field_paths(ann, key + "."))
        else:
            out[key] = info
    return out


MAX_VALUE_CHARS = 10_000  # characters of one --set value (a 40 000-point grid's list is a few hundred)
MAX_VALUE_DEPTH = 8  # nesting of lists in one --set value (the config's deepest is 2: [[x, y], …])


def parse_value(text: str, key: str = "--set") -> Any:
    """A --set value: JSON if it parses (numbers, lists, true/false), else the plain string. ConfigError, naming
    `key`, for a value too long, too deeply nested, or a number of more digits than Python reads."""
    if len(text) > MAX_VALUE_CHARS:
        raise ConfigError(f"{key}: a value of {len(text)} characters; at most {MAX_VALUE_CHARS}")
    depth = deepest = 0
    for c in text:
        depth += (c in "[{") - (c in "]}")
        deepest = max(deepest, depth)
    if deepest > MAX_VALUE_DEPTH:
        raise ConfigError(f"{key}: lists nested {deepest} deep; at most {MAX_VALUE_DEPTH}")
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text
    except (ValueError, RecursionError) as err:  # a number past Python's 4300-digit limit for int()
        raise ConfigError(f"{key}: a number of more digits than this lab reads ({cut(str(err), 60)}); write e.g. 0.5 "
                          "or 1e-5") from None


def parse_sets(pairs: list[str]) -> dict:
    """`key=value` pairs (the CLI's --set, the teacher's preset) → {dotted key: parsed value}."""
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set takes key=value, got {cut(pair)}")
        out[key.strip()] = parse_value(value.strip(), cut(key.strip(), 80))
    return out


def apply_overrides(data: dict, overrides: dict[str, Any]) -> dict:
    """Return a copy of the config dict with dotted keys set; unknown keys raise ConfigError."""
    keys = field_paths()
    out = json.loads(json.dumps(data))
    for key, value in overrides.items():
        if key not in keys:
            close = [k for k in keys if k.split(".")[-1] == key.split(".")[-1]]
            close = close or difflib.get_close_matches(key, keys, n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise ConfigError(f"unknown key {cut(key, 80)!r}{hint}; known keys: {', '.join(sorted(keys))}")
        node = out
        *parents, leaf = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return out


def describe_error(err: ValidationError) -> str:
    """The first problem of a pydantic error as one line: 'field: what is allowed (got value)'."""
    e = err.errors()[0]
    loc = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in e["loc"]).lstrip(".")
    msg = e["msg"].removeprefix("Value error, ")
    got = e.get("input")
    shown = "" if isinstance(got, dict) or got is None or "got" in msg else f" (got {cut(_json(got))})"
    return f"{loc}: {msg}{shown}" if loc else msg


def _json(value) -> str:
    try:
        return json.dumps(value, default=str)
    except (ValueError, RecursionError):
        return cut(value)


def make_config(data: dict, overrides: dict[str, Any] | None = None) -> ExperimentConfig:
    """The config of a lesson's `data` with `overrides` (dotted keys) applied, validated; a bad value raises
    ConfigError naming its key and what is allowed."""
    try:
        return ExperimentConfig.model_validate(apply_overrides(data, overrides or {}))
    except ValidationError as err:
        raise ConfigError(describe_error(err)) from None
