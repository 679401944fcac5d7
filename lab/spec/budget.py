"""What one run may cost, estimated from the config's sizes before it starts.

A server shared by a class and a teacher's batch of runs both need every run bounded: a
run is refused when its estimate exceeds MEMORY_BUDGET_BYTES of memory or TIME_BUDGET_S
of compute on this kind of machine (2 cores). The estimates are upper bounds from the sizes
that drive the work (grid points × actions, samples × features × actions, episodes × steps,
iterations); the rates are conservative figures of `benchmarks/` (e.g. fuzzy Q-iteration
moves 6e8 interpolation weights per second, online Q-learning 57 000 steps per second).
The message names the fields that size the work and the budget.
"""

import math
from dataclasses import dataclass

MEMORY_BUDGET_BYTES = 4 << 30
TIME_BUDGET_S = 30 * 60
FLOPS = 1e8            # multiply-adds per second of the batched numpy/scipy kernels (conservative)
STEPS_PER_S = 2e4      # online environment steps per second, learning included (conservative; 57 000 measured)
REPLAYED_PER_S = 2e5   # replayed transitions per second (conservative; 32 per step at 15 700 steps/s measured)
# The same, compiled (lab/compiled/online.py; 270 000 to 2.1 M steps/s and 5.5 M replayed/s measured), and the
# run's own work per episode beside them (its iterate, history entry and recording: 0.3–0.7 ms measured).
COMPILED_STEPS_PER_S = 2e5
COMPILED_REPLAYED_PER_S = 2e6
EPISODE_S = 2e-3
HISTORY_BYTES = 600    # one iterate's entry in summary.json's history, in memory
NET_FLOPS = 3e9        # flops per second of a small network's batched passes (numpy matmul; ~5e9 measured)
STEP_S = 2e-4          # one Python-stepped plant step with a network's action (0.1 ms measured)
BVP_S = 0.5            # one optimal trajectory of the wheeled pendulum, solve_bvp (0.22 s measured)


@dataclass(frozen=True)
class Estimate:
    bytes: float
    seconds: float
    memory_driver: str   # "samples × features × actions" in words, with the fields to lower
    time_driver: str


def _features(config) -> tuple[int, int]:
    """(number of features, nonzeros per state) of the configured basis."""
    a = config.approximator
    points = math.prod(a.grid)
    if a.type == "tiles":
        per_tiling = math.prod(g + 1 for g in a.grid)
        return a.tilings * per_tiling, a.tilings
    if a.type == "interpolation":
        return points, 2 ** len(a.grid)
    if a.type == "tabular":
        return points, 1
    if a.type == "mlp":
        return a.hidden * (len(a.grid) + 2) + 1, a.hidden * (len(a.grid) + 2) + 1
    if a.type == "llr":
        return a.k * (len(a.grid) + 1), a.k * (len(a.grid) + 1)
    return points, points  # rbf: dense


def dp_cost(config, system) -> Estimate:
    """Model-based DP: max_iter sweeps over grid points × actions × interpolation weights."""
    max_iter, m = config.algorithm.max_iter, len(config.actions)
    n, nnz = _features(config)
    per_sweep = n * m * nnz
    return Estimate(HISTORY_BYTES * max_iter + 40.0 * per_sweep + 24.0 * n * m, max_iter * per_sweep / FLOPS,
                    f"approximator.grid ({n} points) × {m} actions × {nnz} interpolation weights",
                    f"algorithm.max_iter ({max_iter}) sweeps of {n} points × {m} actions")


def batch_cost(config, system) -> Estimate:
    """Batch RL: max_iter least-squares fits over the samples' active features."""
    max_iter, m = config.algorithm.max_iter, len(config.actions)
    n, nnz = _features(config)
    s = config.samples
    width = 8.0 if nnz == n else 12.0  # a dense float, or a sparse entry with its index
    per_iter = s * nnz * (2 + m) + (n * m) ** 2 * (1 + n * m / max(s, 1))
    return Estimate(HISTORY_BYTES * max_iter + width * s * nnz * (2 + m) + 8.0 * (n * m) ** 2,
                    max_iter * per_iter / FLOPS,
                    f"samples ({s}) × {nnz} active features × ({m} actions + 2)",
                    f"algorithm.max_iter ({max_iter}) least-squares fits of {s} samples × {n * m} weights")


def approximation_cost(config, system) -> Estimate:
    """The function-approximation lesson: features of every training sample (and the MLP's epochs)."""
    n, _ = _features(config)
    s = config.samples
    epochs = config.approximator.epochs if "mlp" in config.algorithm.compare else 1
    return Estimate(8.0 * s * n * 3, s * n * epochs / FLOPS,
                    f"samples ({s}) × {n} features", f"samples ({s}) × {n} features × {epochs} MLP epochs")


def is_compiled(config) -> bool:
    """The online learner will run its compiled episodes (lab/compiled: the plant and the basis have them)."""
    from lab.compiled import BASES, ONLINE_STEPS
    from lab.systems import PLANTS

    return PLANTS[config.system].compiled_step in ONLINE_STEPS and config.approximator.type in BASES \
        and config.reward.type == "quadratic"


def online_cost(config, system) -> Estimate:
    """Online learners: episodes × steps, and the replayed transitions."""
    max_iter, m, o = config.algorithm.max_iter, len(config.actions), config.online
    steps = max_iter * math.ceil(o.episode_s / system.dt)
    replayed = steps * o.replay_batch if o.replay else 0
    if is_compiled(config):
        seconds = steps / COMPILED_STEPS_PER_S + replayed / COMPILED_REPLAYED_PER_S + max_iter * EPISODE_S
    else:
        seconds = steps / STEPS_PER_S + replayed / REPLAYED_PER_S
    return Estimate(HISTORY_BYTES * max_iter + 8.0 * math.prod(config.approximator.grid) * m
                    + 64.0 * min(steps, 100_000), seconds, "the basis",
                    f"algorithm.max_iter ({max_iter}) episodes × {math.ceil(o.episode_s / system.dt)} steps"
                    + (f" with online.replay_batch ({o.replay_batch}) replayed per step" if replayed else ""))


def policy_gradient_cost(config, system) -> Estimate:
    """A policy-gradient learner: `online.batch` episodes per gradient step."""
    max_iter, o = config.algorithm.max_iter, config.online
    steps = math.ceil(o.episode_s / system.dt)
    return Estimate(HISTORY_BYTES * max_iter + 8.0 * o.batch * steps * 4, max_iter * o.batch * steps * 20 / FLOPS,
                    f"online.batch ({o.batch}) episodes × {steps} steps",
                    f"algorithm.max_iter ({max_iter}) gradient steps × online.batch ({o.batch}) episodes × "
                    f"{steps} steps")


def lqr_learner_cost(config, system, actor_steps: int = 0) -> Estimate:
    """Model-free LQR learners: least squares over samples_per_iter transitions of (n + m)² features (and HDP's
    actor steps)."""
    max_iter, c = config.algorithm.max_iter, config.lqr
    n = len(system.x_low) + len(system.input_names)
    per_iter = c.samples_per_iter * n ** 4 + actor_steps * n ** 2
    return Estimate(HISTORY_BYTES * max_iter + 8.0 * c.samples_per_iter * n ** 2, max_iter * per_iter / FLOPS,
                    f"lqr.samples_per_iter ({c.samples_per_iter})",
                    f"algorithm.max_iter ({max_iter}) iterations × lqr.samples_per_iter ({c.samples_per_iter})")


def hdp_cost(config, system) -> Estimate:
    """HDP: a model-free LQR learner with its actor's steps."""
    return lqr_learner_cost(config, system, actor_steps=config.lqr.actor_steps)


def matrix_cost(config, system) -> Estimate:
    """Model-based LQR and baselines: max_iter iterations of n × n matrix algebra."""
    max_iter, n = config.algorithm.max_iter, len(system.x_low)
    return Estimate(HISTORY_BYTES * max_iter, max_iter * n ** 3 / FLOPS, "the plant",
                    f"algorithm.max_iter ({max_iter}) iterations")


def study_cost(config, system) -> Estimate:
    """The grid study: every measured grid's transition model (≤ max_points points × 3 actions × 16 weights)."""
    s = config.study
    weights = sum(min(n**4, s.max_points) * 3 * 16 for n in s.points_per_axis) * 3
    biggest = s.max_points * 3 * 16
    return Estimate(40.0 * biggest, weights * 20 / FLOPS, f"study.max_points ({s.max_points})",
                    f"study.points_per_axis ({s.points_per_axis}) grids on 3 plants")


def _network_weights(sizes) -> int:
    return sum(o * i + o for i, o in zip(sizes[:-1], sizes[1:]))


def dqn_cost(config, system) -> Estimate:
    """DQN: per step one mini-batch forward and backward pass and the target's forward pass (8 flops a weight and
    row), and the replay memory."""
    n, m, net, o = len(system.x_low), len(config.actions), config.network, config.online
    episodes, steps = config.algorithm.max_iter, math.ceil(o.episode_s / system.dt)
    w = _network_weights([n, *net.hidden, m])
    return Estimate(HISTORY_BYTES * episodes + 8.0 * net.memory * (2 * n + 3) + 8.0 * 4 * w * net.batch,
                    episodes * steps * (w * net.batch * 8 / NET_FLOPS + STEP_S),
                    f"network.memory ({net.memory}) transitions",
                    f"algorithm.max_iter ({episodes}) episodes × {steps} steps × network.batch ({net.batch})")


def nfq_cost(config, system) -> Estimate:
    """NFQ: after each episode, every transition so far refitted (network.epochs passes forward and back, a Python
    step per mini-batch) and its targets computed for every action."""
    n, m, net, o = len(system.x_low), len(config.actions), config.network, config.online
    episodes, steps = config.algorithm.max_iter, math.ceil(o.episode_s / system.dt)
    w = _network_weights([n + 1, *net.hidden, 1])
    stored = episodes * steps + net.hints  # transitions (and hints) at the last refit
    rows = episodes * (episodes + 1) / 2 * steps + episodes * net.hints  # Σ_k (rows refitted after episode k)
    # memory: the transitions (float64), their scaled inputs (float32), and the targets' pass over every action
    per_row = 8 * (2 * n + 3) + 4 * (n + 1) + 4 * 2 * m * (sum(net.hidden) + 1)
    return Estimate(HISTORY_BYTES * episodes + stored * per_row,
                    rows * w * (6 * net.epochs + 2 * m) / NET_FLOPS + rows / net.batch * net.epochs * STEP_S
                    + episodes * steps * STEP_S,
                    f"algorithm.max_iter ({episodes}) episodes × {steps} steps",
                    f"algorithm.max_iter ({episodes}) refits of up to {episodes * steps} transitions × "
                    f"network.epochs ({net.epochs})")


def comparison_cost(config, system) -> Estimate:
    """The wheeled study: NFQ's, and the optimal trajectories of optSF (≈ 0.2 s a BVP) with its fit."""
    c = config.comparison
    nfq = nfq_cost(config, system)
    return Estimate(nfq.bytes + 8.0 * c.trajectories * (c.trajectory_s / 0.01 + 1) * 6,
                    nfq.seconds + c.trajectories * BVP_S, nfq.memory_driver,
                    f"{nfq.time_driver}, and comparison.trajectories ({c.trajectories}) optimal trajectories")


def mpc_cost(config, system) -> Estimate:
    """MPC: one sparse QP of (N + 1) n + N m variables per step (OSQP: ~1 ms for N = 50 measured), and its policy
    map (one QP per map point)."""
    n, m, c = len(system.x_low), len(system.input_names), config.mpc
    variables = (c.horizon + 1) * n + c.horizon * m
    per_qp = 2e-4 + variables * 2e-5
    return Estimate(HISTORY_BYTES * c.steps + 8.0 * 200 * variables**2, (c.steps + MAP_POINTS) * per_qp,
                    f"mpc.horizon ({c.horizon})", f"mpc.steps ({c.steps}) QPs of mpc.horizon ({c.horizon}) steps")


MAP_POINTS = 41 * 41  # the page's MPC policy map


def nmpc_cost(config, system) -> Estimate:
    """NMPC: one IPOPT solve per control period (the pendulum: ~2 ms per horizon step, the first solve ~10× that,
    measured), the problem built once."""
    c = config.nmpc
    periods = int(round(c.duration_s / c.period))
    return Estimate(HISTORY_BYTES * periods + 1e6 * c.horizon, 0.5 + periods * c.horizon * 2e-3,
                    f"nmpc.horizon ({c.horizon})", f"nmpc.duration_s ({c.duration_s:g}) / nmpc.period "
                    f"({c.period:g}) solves of nmpc.horizon ({c.horizon}) periods")


def pid_cost(config, system) -> Estimate:
    """PID: the step responses of four controllers stepped together (~40 µs a step, measured), python-control's
    analysis (~50 ms)."""
    steps = int(config.pid.duration_s / system.dt)
    return Estimate(8.0 * 4 * (steps + 1) * (len(system.state_names) + 3), 0.05 + steps * 4e-5,
                    f"pid.duration_s ({config.pid.duration_s:g})", f"pid.duration_s ({config.pid.duration_s:g})")


def rl_mpc_cost(config, system) -> Estimate:
    """RL + MPC: per fit, the episodes and the trials stepped together (~30 µs a batched step, measured) and one
    LSTD solve; once, the first episodes and three scorings of nominal MPC, one QP a state and step."""
    c, n = config.rl_mpc, len(system.state_names)
    features = n * (n + 1) // 2 + 1
    variables = (c.horizon + 1) * n + c.horizon
    per_qp = 2e-4 + variables * 2e-5
    qps = c.episode_steps * (c.episodes + 3 * (c.trials + 1))
    batched = c.iterations * 2 * c.episode_steps * (3e-5 + (c.episodes + c.trials) * n * 1e-7)
    memory = 8.0 * c.episodes * (c.episode_steps + 1) * (n + 2 * features) + 8.0 * 200 * variables**2
    return Estimate(memory, qps * per_qp + batched, f"rl_mpc.episodes ({c.episodes}) × rl_mpc.episode_steps "
                    f"({c.episode_steps})", f"rl_mpc.episodes ({c.episodes}) and rl_mpc.trials ({c.trials}) "
                    f"closed loops of nominal MPC (horizon {c.horizon})")


def check(e: Estimate) -> None:
    """Raise ValueError, naming what sizes the work and the budget, if the run's estimate exceeds it."""
    if e.bytes > MEMORY_BUDGET_BYTES:
        raise ValueError(f"{e.memory_driver} need ≈ {_bytes(e.bytes)} of memory; one run may use at most "
                         f"{_bytes(MEMORY_BUDGET_BYTES)} (make one of them smaller)")
    if e.seconds > TIME_BUDGET_S:
        raise ValueError(f"{e.time_driver} may take up to ≈ {_duration(e.seconds)} on this machine; one run may "
                         f"take at most {_duration(TIME_BUDGET_S)} (make one of them smaller)")


def _bytes(b: float) -> str:
    return f"{b / 2**30:.1f} GiB" if b >= 2**30 else f"{b / 2**20:.0f} MiB"


def _duration(s: float) -> str:
    return f"{s / 3600:.1f} h" if s >= 3600 else f"{s / 60:.0f} min" if s >= 60 else f"{s:.0f} s"
