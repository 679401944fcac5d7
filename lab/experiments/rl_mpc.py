"""MPC with a learned terminal value against nominal MPC on a wrong model (the course's RL + MPC part).

The run's iterates are the fits of V_θ (lab/algorithms/rl_mpc.py). Every controller acts on the true plant and
plans with the model Â, B̂ of `rl_mpc.model_stiffness` and `rl_mpc.model_mass` (1 and 1: the true model):

- nominal MPC, horizon `rl_mpc.horizon` and horizon 1: stage cost xᵀQx + Ru², terminal cost x_NᵀQx_N (do-mpc's
  example), the plant's box on u and x, solved by OSQP (lab/algorithms/mpc.py);
- RL + MPC: horizon 1 and the terminal value V_θ learned from closed-loop data with the sparse reward;
- for reference, nominal MPC with the true model.

Each is scored by its mean return (the sparse reward, −1 per step outside ‖x‖∞ ≤ ε) from `rl_mpc.trials` fixed
starts, the same for every seed and setting. summary.json's `mpc` block holds the RL + MPC closed loop from the
lesson's start (violations, infeasible steps, max |u|, quadratic cost) and one comparison row per controller.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lab.algorithms import mpc, rl_mpc
from lab.algorithms.iterate import Iterate
from lab.experiments.base import Experiment
from lab.experiments.lqr import LQR_LAYOUT

TRIAL_SEED = 20_170_101  # the fixed starts do not move with the run's seed
SLICE_SHAPE = (41, 41)
LEARNED = "RL + MPC N = 1"  # the learned controller's name in the comparison


@dataclass(eq=False)
class RLMPCExperiment(Experiment):
    layout = LQR_LAYOUT

    @cached_property
    def model(self) -> tuple[np.ndarray, np.ndarray]:
        """(Â, B̂): the model every MPC here plans with."""
        c = self.config.rl_mpc
        return self.system.model(c.model_stiffness, c.model_mass)

    @cached_property
    def weights(self) -> tuple[np.ndarray, float]:
        return np.diag(self.config.reward.q), float(self.config.reward.r)

    @cached_property
    def settings(self) -> rl_mpc.LearningSettings:
        c = self.config.rl_mpc
        return rl_mpc.LearningSettings(iterations=c.iterations, episodes=c.episodes, episode_steps=c.episode_steps,
                                    noise=c.noise, start_width=c.start_width, epsilon=c.epsilon,
                                    gamma=self.config.gamma, R=self.weights[1],
                                    refit_all=c.refit_all, relabel=c.relabel)

    @cached_property
    def trial_starts(self) -> np.ndarray:
        c = self.config.rl_mpc
        rng = np.random.default_rng(TRIAL_SEED)
        return rng.uniform(-c.start_width, c.start_width, (c.trials, len(self.system.state_names)))

    @property
    def initial_state(self) -> np.ndarray:
        return np.asarray(self.config.evaluation.initial_state, float)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The true plant (do-mpc's A and B)."""
        return self.system.step(x, u)

    def nominal(self, horizon: int, model: tuple[np.ndarray, np.ndarray] | None = None) -> mpc.MPC:
        """Nominal MPC on the model (default Â, B̂): terminal cost xᵀQx, the plant's bounds on u and x."""
        (A, B), (Q, R), p = model or self.model, self.weights, self.system
        return mpc.MPC(A, B, Q, R * np.eye(1), horizon, p.u_low, p.u_high, P=Q, x_low=p.x_low, x_high=p.x_high,
                       warm=False)

    def learn(self, rng: np.random.Generator):
        p, (A, B) = self.system, self.model
        return rl_mpc.run(self.step, A, B, p.u_low, p.u_high, rows_policy(self.nominal(self.config.rl_mpc.horizon)),
                          self.trial_starts, self.settings, rng)

    def done(self, it: Iterate) -> bool:
        return it.k >= min(self.config.rl_mpc.iterations, self.config.algorithm.max_iter)

    def natural_end(self) -> tuple[int, str]:
        return self.config.rl_mpc.iterations, "fits of V_θ (rl_mpc.iterations)"

    def controller(self, it: Iterate) -> rl_mpc.Policy:
        """RL + MPC: the one-step problem with the terminal value V_θ of the iterate."""
        (A, B), p = self.model, self.system
        return rl_mpc.one_step_mpc(A, B, self.weights[1], self.config.gamma * it.P, p.u_low, p.u_high)

    def scores(self, policy: rl_mpc.Policy) -> tuple[float, np.ndarray, np.ndarray]:
        """(mean return from the fixed starts, the closed loop's states and inputs from the lesson's start)."""
        s, p = self.settings, self.system
        starts = np.vstack([self.trial_starts, self.initial_state])
        x, u = rl_mpc.episodes(self.step, policy, starts, s.episode_steps, p.u_low, p.u_high)
        return float(rl_mpc.returns(x[:-1], s.epsilon).mean()), x[-1], u[-1]

    def nominal_controllers(self) -> dict[str, mpc.MPC]:
        """The comparison's nominal MPCs by name: horizon N and 1 on the model, and horizon N on the true model."""
        N = self.config.rl_mpc.horizon
        return {f"MPC N = {N}, its model": self.nominal(N), "MPC N = 1, its model": self.nominal(1),
                f"MPC N = {N}, true model": self.nominal(N, (self.system.A, self.system.B))}

    def closed_loop(self, policy: rl_mpc.Policy, x0) -> tuple[np.ndarray, np.ndarray]:
        """The states (T + 1, n) and inputs (T, m) of one episode from x0."""
        p = self.system
        x, u = rl_mpc.episodes(self.step, policy, np.atleast_2d(np.asarray(x0, float)), self.settings.episode_steps,
                               p.u_low, p.u_high)
        return x[0], u[0]

    @cached_property
    def baselines(self) -> dict[str, dict]:
        """The nominal controllers, each scored: name → {mean_return, x, u, infeasible} (x, u from the lesson's
        start). Once per run: the page's extra and the summary share it."""
        rows = {}
        for name, controller in self.nominal_controllers().items():
            mean_return, x, u = self.scores(rows_policy(controller))
            infeasible = int((~mpc.closed_loop(controller, self.step, self.initial_state, len(u)).feasible).sum())
            rows[name] = {"mean_return": mean_return, "x": x, "u": u, "infeasible": infeasible}
        return rows

    def figures(self, x: np.ndarray, u: np.ndarray, infeasible: int, mean_return: float) -> dict:
        """What summary.json's `mpc` block says of one controller."""
        (Q, R), p = self.weights, self.system
        return {"mean_return": mean_return,
                **mpc.loop_figures(x, u, Q, R * np.eye(1), p.x_low, p.x_high, p.u_low, p.u_high, infeasible)}

    def value_slice(self, it: Iterate) -> tuple[np.ndarray, np.ndarray]:
        """V_θ on the positions' plane (velocities 0) over the starts' square ±1.5 w: (axes' values, V (41, 41))."""
        w = 1.5 * self.config.rl_mpc.start_width
        g = np.linspace(-w, w, SLICE_SHAPE[0])
        p1, p2 = np.meshgrid(g, g, indexing="ij")
        x = np.zeros((p1.size, 4))
        x[:, 0], x[:, 2] = p1.ravel(), p2.ravel()
        return g, rl_mpc.value(it.theta, x).reshape(SLICE_SHAPE)

    def with_model(self, t: float) -> "RLMPCExperiment":
        """The same experiment planning with a model t of the way from the true one (t = 0) to the lesson's (t = 1)."""
        c = self.config.rl_mpc
        scaled = c.model_copy(update={"model_stiffness": 1 + t * (c.model_stiffness - 1),
                                      "model_mass": 1 + t * (c.model_mass - 1), "fidelity_points": 0})
        return RLMPCExperiment(self.config.model_copy(update={"rl_mpc": scaled}))

    def fidelity(self) -> list[dict]:
        """The source's combined picture, a continuum of model fidelities: for models from the true one (model error
        0) to 1.25 × the lesson's (1: the lesson's model), the mean return of RL + MPC N = 1 after its fits (the
        run's seed) and of the nominal MPCs N and 1 on that model. The true model's N-step MPC is the good-model
        baseline; the lesson's model's, the bad-model one."""
        N, rows = self.config.rl_mpc.horizon, []
        for t in np.linspace(0, 1.25, self.config.rl_mpc.fidelity_points):
            exp = self.with_model(float(t))
            last = None
            for last in exp.iterates():
                if exp.done(last):
                    break
            row = {"model_error": float(t), "model_stiffness": exp.config.rl_mpc.model_stiffness,
                   "model_mass": exp.config.rl_mpc.model_mass, LEARNED: exp.scores(exp.controller(last))[0]}
            for name in (f"MPC N = {N}, its model", "MPC N = 1, its model"):
                row[name] = exp.scores(rows_policy(exp.nominal_controllers()[name]))[0]
            rows.append(row)
        return rows

    def record_final(self, rec, it: Iterate, rollout=None) -> dict:
        mean_return, x, u = self.scores(self.controller(it))
        learned = self.figures(x, u, 0, mean_return)
        rows = [{"controller": LEARNED, **learned}]
        for name, b in self.baselines.items():
            rows.append({"controller": name, **self.figures(b["x"], b["u"], b["infeasible"], b["mean_return"])})
        c = self.config.rl_mpc
        rec.document("mpc/comparison", it.k, "\n".join(f"{r['controller']}: mean return {r['mean_return']:.2f}"
                                                          for r in rows))
        out = {"mpc": {**learned, "horizon": 1, "terminal": "learned V_θ", "epsilon": c.epsilon,
                       "model": {"stiffness": c.model_stiffness, "mass": c.model_mass}, "relabel": c.relabel,
                       "comparison": rows}}
        if c.fidelity_points:
            out["mpc"]["fidelity"] = self.fidelity()
        return out

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        A, B = self.model
        out = {"A_model": A, "B_model": B}
        return out if it is None else {**out, "theta": it.theta, "P": it.P}


def rows_policy(controller: mpc.MPC) -> rl_mpc.Policy:
    """The MPC's u₀* for each row of states, one QP each (0 where the QP is infeasible)."""
    zero = np.zeros(controller.m)
    return lambda x: np.array([s.u if (s := controller.solve(row)).feasible else zero for row in x])
