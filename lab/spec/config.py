"""Experiment configuration: the one source of parameter names, bounds, defaults and help texts.

The CLI's `--set` keys are the dotted paths of these fields; the page builds its sliders
and tooltips from the same `Field(description=..., ge=..., le=...)` declarations.
"""

import contextlib
import difflib
import json
import math
from collections.abc import Iterator
from typing import TYPE_CHECKING, Annotated, Any, Literal, get_args, get_origin

from pydantic import (
    BaseModel,
    Field,
    ValidationError,
    create_model,
    field_validator,
    model_validator,
)

from lab.approximators import BASES, REGRESSORS
from lab.common.settings import MAX_WEIGHT, Strict, Weight, tracking
from lab.common.text import cut
from lab.spec.registry import ALGORITHMS, Algorithm, sections
from lab.systems import PLANTS

MAX_GRID_POINTS = 250_000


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


@contextlib.contextmanager
def reads() -> Iterator[set[str]]:
    """The dotted keys of the settings read while the block runs (a run's reads: what it applied). A `--set` key
    that its run never read did nothing in that lesson: the CLI says so."""
    keys: set[str] = set()
    with tracking() as read:
        try:
            yield keys
        finally:
            named: dict[Any, str] = {info.annotation: name + "." for name, info in config_model().model_fields.items()
                     if isinstance(info.annotation, type) and issubclass(info.annotation, BaseModel)}
            keys |= {("" if issubclass(cls, ExperimentConfig) else named.get(cls, "?.")) + field for cls, field in read}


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














class ExperimentConfig(Strict):
    """A run's whole config, as a lesson's TOML and `--set` give it (the keys are the dotted field paths): the plant,
    the discount, the actions and the samples, the algorithm, the basis, the reward and the evaluation, then one
    section per registered algorithm's own settings (`lab/spec/registry.py`: `sections`). Cross-field checks (the
    algorithm's needs, the sizes per state) come from the registries.

    This class holds the fields every run has; `config_model()` is it with the sections added, the model a config
    is validated with (`make_config`)."""
    system: str = Field(description="plant (or target function), lab/systems")
    gamma: float = Field(0.98, ge=0, le=1, description="discount factor γ, in [0, 1) (up to 1 for the LQR family)")
    actions: list[float] = Field([-3, -1, 0, 1, 3], min_length=1, max_length=101, description="discrete actions")
    samples: int = Field(7500, ge=1, le=2_000_000, description="transitions (or training points) drawn at random")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="seed of every random draw")
    algorithm: AlgorithmConfig
    approximator: ApproximatorConfig = ApproximatorConfig()
    reward: RewardConfig = RewardConfig()
    evaluation: EvaluationConfig = EvaluationConfig()

    if TYPE_CHECKING:
        def __getattr__(self, section: str) -> Any:
            """An algorithm's settings section (its model is beside the algorithm, e.g. `MPCSettings`)."""

    def value(self, key: str) -> Any:
        """The value of a dotted key, e.g. `reward.q` (a `--set` key)."""
        node: Any = self
        for part in key.split("."):
            node = getattr(node, part)
        return node

    def __reduce__(self):
        """Pickled as its data (a worker rebuilds it with its own `config_model()`)."""
        return make_config, (self.model_dump(),)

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


_models: dict[tuple, type[ExperimentConfig]] = {}


def config_model() -> type[ExperimentConfig]:
    """ExperimentConfig with a field for each settings section the registered algorithms declare (made again when
    an algorithm that brings a new one is registered)."""
    found = sections()
    if found not in _models:
        taken = set(ExperimentConfig.model_fields) & {name for name, _ in found}
        if taken:
            raise ValueError(f"settings sections {sorted(taken)} are names of the config's own fields")
        fields: dict[str, Any] = {name: (model, Field(default_factory=model)) for name, model in found}
        _models[found] = create_model("ExperimentConfig", __base__=ExperimentConfig, __module__=__name__, **fields)
    return _models[found]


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


def field_paths(model: type[BaseModel] | None = None, prefix: str = "") -> dict[str, Any]:
    """Every settable dotted key, mapped to its pydantic FieldInfo."""
    model = model or config_model()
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
        return config_model().model_validate(apply_overrides(data, overrides or {}))
    except ValidationError as err:
        raise ConfigError(describe_error(err)) from None
