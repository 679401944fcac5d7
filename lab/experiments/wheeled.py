"""The wheeled pendulum's study: LQR, optSF and NFQ from seven initial conditions, on one cost table.

The run's iterates are NFQ's episodes (lab/algorithms/nfq.py); LQR (on the continuous linearization) and optSF
(optimal trajectories regressed into a state feedback, lab/algorithms/optsf.py) depend only on the plant and the
weights, so they are computed once per setting and kept on disk (lab/experiments/cache.py). Each controller is judged in
closed loop from each condition: LQR and optSF act in continuous time (the feedback evaluated at every stage of
the 1 ms RK4 steps, as the source evaluates them; `comparison.feedback_hold_ms` samples and holds them instead),
NFQ every 10 ms (its control period, a zero-order hold). The table's J = x(t_f)ᵀ S x(t_f) + ∫₀^{t_f} (xᵀQx + R u²) dt; a
controller "stabilizes" a condition when its body never falls (|θ| < π/2) and its closed loop, continued SETTLE_S
past t_f, spends the last second inside X⁺ = {|x| ≤ 0.05 m, |θ| ≤ 0.03 rad}.
"""

from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from lab.algorithms import lqr, optsf, pontryagin
from lab.algorithms.iterate import Iterate
from lab.approximators.mlp import MLP
from lab.experiments.base import Jobs, serial_jobs
from lab.experiments.cache import cached
from lab.experiments.network import NetworkExperiment

CONDITIONS = ((0.0, np.pi / 9), (0.0, 2 * np.pi / 9), (0.3, 0.0), (0.7, 0.0), (0.5, np.pi / 6), (0.5, np.pi / 4),
              (0.0, np.pi / 3))  # (x₀ m, θ₀ rad), at rest: the source's seven initial conditions
CONTROLLERS = ("LQR", "optSF", "NFQ")
START_BOX = np.array([1.0, np.pi / 4, 1.0, 1.0])  # optSF's trajectories start uniform in ± this
FINE_DT = 1e-3
NFQ_HOLD = 0.01
SETTLE_S = 4.0
GOAL = (0.05, 0.03)  # X⁺ on (x, θ), NFQ's goal set
NOT_OPTSF = {"curve_seeds", "feedback_hold_ms"}  # comparison settings optSF's trajectories and fit do not depend on
JOB_TIMEOUT_S = 900  # a page's optSF jobs that have not come back by then are given up (the thread ends)
FORMAT = 1  # bump when what a cached optSF holds (or how it is computed) changes


@dataclass(frozen=True)
class Feedback:
    """optSF's learned state feedback and how it was made."""

    model: MLP
    mse: float
    solved: int
    failed: int
    samples: int


@dataclass(frozen=True)
class ClosedLoop:
    controller: str
    x0: np.ndarray
    cost: float
    stabilized: bool
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray


def optimal_trajectories_on(jobs: Jobs, chunks: int | None = None) -> Callable:
    """A `solve` for `WheeledStudyExperiment.optsf` that spreads the starts over `jobs`' processes (one job per
    chunk of starts, `chunks` default: eight per process, since a start that needs continuation takes several
    times as long as one that does not)."""

    def solve(problem, starts, K, P) -> optsf.Dataset:
        parts = np.array_split(starts, min(len(starts), chunks or 8 * jobs.size))
        return optsf.merge(jobs(optsf.optimal_dataset, [(problem, part, K, P) for part in parts], JOB_TIMEOUT_S))

    return solve


@dataclass(eq=False)
class WheeledStudyExperiment(NetworkExperiment):
    is_nfq = True

    @cached_property
    def weights(self) -> tuple[np.ndarray, float, np.ndarray]:
        """Q, R and S of the cost."""
        r, c = self.config.reward, self.config.comparison
        return np.diag(r.q), float(r.r), np.diag(c.terminal)

    @cached_property
    def lqr_solution(self) -> tuple[np.ndarray, np.ndarray]:
        """K and P of the continuous-time LQR on the upright linearization, u = −Kx."""
        Q, R, _ = self.weights
        A, B = self.system.linearize()
        K, P, _ = lqr.lqr(A, B, Q, np.array([[R]]))
        return K, P

    def optimal_problem(self, t_f: float) -> pontryagin.OptimalProblem:
        """The cost table's problem: the plant with its torque limit ±ū."""
        Q, R, S = self.weights
        return pontryagin.OptimalProblem(self.system, Q, R, S, float(self.system.max_torque), t_f)

    def trajectory_problem(self, t_f: float) -> pontryagin.OptimalProblem:
        """The problem optSF's optimal trajectories solve: with the limit inside the BVP (comparison.bvp_input_limit),
        else unconstrained, u* = −R⁻¹gᵀλ/2 as the source has it (constraints are its future work)."""
        problem = self.optimal_problem(t_f)
        return problem if self.config.comparison.bvp_input_limit else replace(problem, u_max=np.inf)

    @cached_property
    def optsf_starts(self) -> np.ndarray:
        n = self.config.comparison.trajectories
        return np.random.default_rng(self.config.seed).uniform(-1, 1, (n, 4)) * START_BOX

    def optsf_settings(self) -> dict:
        cfg, p = self.config, self.system
        return {"format": FORMAT, "plant": [p.m_w, p.m_p, p.g, p.b, p.c, p.r, p.max_torque],
                "q": list(cfg.reward.q), "r": cfg.reward.r,
                "comparison": cfg.comparison.model_dump(mode="json", exclude=NOT_OPTSF),
                "seed": cfg.seed}

    def optsf(self, solve: Callable | None = None, fit: Callable | None = None, wait: bool = True) -> Feedback:
        """optSF's feedback from the disk cache, else computed: the optimal trajectories from `optsf_starts` (by
        `solve(problem, starts, K, P)`, default here, or spread over an executor's workers: `warm_optsf`) and the MLP
        fitted to them (by `fit(data)`, default `fitted_optsf` here). `wait=False` (a run's worker): compute it here
        rather than wait while the page's jobs compute it (they may need this very worker)."""
        c = self.config.comparison
        problem = self.trajectory_problem(c.trajectory_s)

        def compute() -> dict[str, np.ndarray]:
            data = (solve or optsf.optimal_dataset)(problem, self.optsf_starts, *self.lqr_solution)
            return (fit or (lambda d: fitted_optsf(self.config, d)))(data)

        f = cached("optsf", self.optsf_settings(), compute, wait=wait)
        model = MLP(self.system.x_low, self.system.x_high, hidden=c.hidden, activation="relu")
        model.w, (model.y_mean, model.y_std) = f["w"], (float(v) for v in f["y"])
        solved, failed, samples = (int(v) for v in f["counts"])
        return Feedback(model, float(f["mse"]), solved, failed, samples)

    def curve_settings(self) -> dict:
        """What NFQ's learning curves depend on (the cache's key): not the cost table's weights, nor optSF."""
        cfg = self.config
        return {"format": FORMAT, "seeds": curve_seeds(cfg), "actions": list(cfg.actions), "gamma": cfg.gamma,
                "episodes": cfg.algorithm.max_iter, "online": cfg.online.model_dump(mode="json"),
                "network": cfg.network.model_dump(mode="json"), "evaluation": cfg.evaluation.model_dump(mode="json")}

    def nfq_curves(self, jobs: Jobs = serial_jobs, wait: bool = True,
                   compute: bool = True) -> dict[str, np.ndarray] | None:
        """NFQ's learning curve over `comparison.curve_seeds` seeds (the source's Fig. 6): each seed's episode costs
        and failures, (seeds, episodes); from the disk cache, else computed (one job per seed on `jobs`).
        compute=False: None when not on disk yet."""
        if not self.config.comparison.curve_seeds:
            return None
        settings = self.curve_settings()
        if not compute:
            from lab.experiments.cache import cache_dir, key_of, load

            return load(cache_dir() / "nfq_curves" / f"{key_of(settings)}.npz", settings)

        def work() -> dict[str, np.ndarray]:
            args = [(self.config, seed) for seed in curve_seeds(self.config)]
            runs = jobs(nfq_curve_job, args, JOB_TIMEOUT_S)
            return {"cost": np.array([r[0] for r in runs]), "failed": np.array([r[1] for r in runs])}

        return cached("nfq_curves", settings, work, wait=wait)

    def prepare(self, jobs: Jobs = serial_jobs) -> None:
        """A headless run: optSF's trajectories and NFQ's curves over seeds, spread over `jobs` (`lab run` gives
        one process per core), unless on disk."""
        from lab.experiments.cache import cache_dir, key_of

        if not (cache_dir() / "optsf" / f"{key_of(self.optsf_settings())}.npz").exists():
            warm_optsf(self.config, jobs)
        if self.config.comparison.curve_seeds and self.nfq_curves(compute=False) is None:
            self.nfq_curves(jobs)

    def controller_policy(self, controller: str, nfq_theta: np.ndarray | None = None,
                          feedback: Feedback | None = None) -> tuple[Callable, float | None]:
        """A controller as (x ↦ u (rows, 1), its hold): LQR; optSF (given, else from the cache or computed); NFQ
        with the network's weights."""
        hold = self.config.comparison.feedback_hold_ms / 1e3  # 0: continuous
        if controller == "LQR":
            K, _ = self.lqr_solution
            return (lambda x: -x @ K.T), hold
        if controller == "optSF":
            model = (feedback or self.optsf(wait=False)).model
            return (lambda x: model(x)[:, None]), hold
        if controller == "NFQ" and nfq_theta is not None:
            return self.q_function(nfq_theta).policy, NFQ_HOLD
        raise ValueError(f"controller: one of {', '.join(CONTROLLERS)} (NFQ with its network), not {controller!r}")

    def policies(self, nfq_theta: np.ndarray | None,
                 feedback: Feedback | None = None) -> dict[str, tuple[Callable, float | None]]:
        """Every controller (NFQ only with its weights)."""
        names = CONTROLLERS if nfq_theta is not None else CONTROLLERS[:2]
        return {name: self.controller_policy(name, nfq_theta, feedback) for name in names}

    def closed_loops(self, controller: str, policy, hold, starts: np.ndarray) -> list[ClosedLoop]:
        """The controller from each start for t_f + SETTLE_S: its table cost over [0, t_f] and the verdict."""
        t_f = self.config.comparison.t_f
        steps = int(round((t_f + SETTLE_S) / FINE_DT))
        J, t, x, u = pontryagin.closed_loops(self.optimal_problem(t_f), policy, np.asarray(starts, float), FINE_DT,
                                             hold, steps)
        return [ClosedLoop(controller, x[s, 0], float(J[s]), stabilized(t, x[s]), t, x[s], u[s])
                for s in range(len(x))]

    def cost_table(self, nfq_theta: np.ndarray | None, feedback: Feedback | None = None) -> list[dict]:
        """One row per condition: {"x0", "theta0", "J_lqr", "J_optsf", "J_nfq"}, None where it is not stabilized."""
        starts = np.array([(x0, th0, 0.0, 0.0) for x0, th0 in CONDITIONS])
        rows = [{"x0": x0, "theta0": th0} for x0, th0 in CONDITIONS]
        for name, (policy, hold) in self.policies(nfq_theta, feedback).items():
            for row, loop in zip(rows, self.closed_loops(name, policy, hold, starts), strict=True):
                row[f"J_{name.lower()}"] = loop.cost if loop.stabilized else None
        for row in rows:
            row.setdefault("J_nfq", None)
        return rows

    def record_final(self, rec, it: Iterate, rollout=None) -> dict:
        extra = super().record_final(rec, it, rollout)
        feedback = self.optsf(wait=False)
        table = self.cost_table(None if it is None else it.theta, feedback)
        rec.document("study/cost_table", 0 if it is None else it.k, table_markdown(table))
        K, _ = self.lqr_solution
        extra["cost_table"] = table
        extra["optsf"] = {"trajectories": feedback.solved, "failed": feedback.failed, "samples": feedback.samples,
                          "validation_mse": feedback.mse, "weights": int(feedback.model.w.size)}
        extra["lqr_gain"] = [float(k) for k in K.ravel()]
        if self.config.comparison.curve_seeds:
            curves = self.nfq_curves(compute=False)  # the page's are computing on the workers meanwhile, or done
            extra["nfq_curves"] = None if curves is None else curve_summary(curves, curve_seeds(self.config))
        return extra

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        out = super().params(it)
        out["lqr_gain"] = self.lqr_solution[0]
        out["optsf_weights"] = self.optsf(wait=False).model.w
        return out


def stabilized(t: np.ndarray, x: np.ndarray) -> bool:
    """The body never fell (|θ| < π/2) and the last second lies in X⁺ = {|x| ≤ 0.05 m, |θ| ≤ 0.03 rad}."""
    last = t >= t[-1] - 1.0
    return bool(np.isfinite(x).all() and (np.abs(x[:, 1]) < np.pi / 2).all()
                and (np.abs(x[last, 0]) <= GOAL[0]).all() and (np.abs(x[last, 1]) <= GOAL[1]).all())


def table_markdown(rows: list[dict]) -> str:
    """The cost table as Markdown, "not stabilized" where a cost is None."""
    head = "| x₀ (m) | θ₀ (rad) | " + " | ".join(f"J {c}" for c in CONTROLLERS) + " |"
    lines = [head, "|" + "---|" * (2 + len(CONTROLLERS))]
    for r in rows:
        cells = [f"{r[f'J_{c.lower()}']:.2f}" if r[f"J_{c.lower()}"] is not None else "not stabilized"
                 for c in CONTROLLERS]
        lines.append(f"| {r['x0']:g} | {r['theta0']:.3f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def warm_optsf(config, jobs: Jobs) -> Feedback:
    """optSF's feedback for the config, computed on `jobs`' processes when it is not on disk yet: the optimal
    trajectories as parallel jobs, then the fit as one more job. The page calls this from a thread of its own
    (it only waits for the jobs on its executor's workers), so that neither its session nor the server computes."""
    fit = lambda data: jobs(fitted_optsf, [(config, data)], JOB_TIMEOUT_S)[0]  # noqa: E731
    return WheeledStudyExperiment(config).optsf(solve=optimal_trajectories_on(jobs), fit=fit)


def fitted_optsf(config, data: optsf.Dataset) -> dict[str, np.ndarray]:
    """optSF's MLP fitted to the trajectories, as the arrays the cache keeps (also a worker's job)."""
    if not data.solved:
        raise ValueError("optSF: none of the optimal trajectories converged")
    exp = WheeledStudyExperiment(config)
    model, mse = optsf.fit_state_feedback(data, exp.system.x_low, exp.system.x_high, seed=config.seed,
                                          hidden=config.comparison.hidden)
    return {"w": model.w, "y": np.array([model.y_mean, model.y_std]), "mse": np.array(mse),
            "counts": np.array([data.solved, data.failed, len(data.u)])}


def curve_seeds(config) -> list[int]:
    return [config.seed + i for i in range(config.comparison.curve_seeds)]


def nfq_curve_job(config, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """One seed's NFQ learning (a worker's job, about 45 s): its episodes' costs and whether each ended in failure."""
    exp = WheeledStudyExperiment(config.model_copy(update={"seed": seed}))
    costs, failed = [], []
    for it in exp.iterates():
        costs.append(it.diagnostics["episode_cost"])
        failed.append(it.diagnostics["failed"])
        if exp.done(it):
            break
    return np.array(costs), np.array(failed, bool)


def curve_summary(curves: dict[str, np.ndarray], seeds: list[int]) -> dict:
    """summary.json's `nfq_curves`: the mean episode cost over the seeds and how many of them failed, per episode."""
    return {"seeds": seeds, "mean_cost": curves["cost"].mean(axis=0).tolist(),
            "failed": curves["failed"].sum(axis=0).astype(int).tolist(),
            "last_failure": [int(np.flatnonzero(f)[-1]) + 1 if f.any() else 0 for f in curves["failed"]]}


def closed_loop_job(config, controller: str, nfq_theta: np.ndarray | None, start) -> ClosedLoop:
    """One controller's closed loop from one start (a worker's job: 6 s of 1 ms RK4 steps in Python)."""
    exp = WheeledStudyExperiment(config)
    policy, hold = exp.controller_policy(controller, nfq_theta)
    return exp.closed_loops(controller, policy, hold, np.asarray(start, float)[None])[0]
