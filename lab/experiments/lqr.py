"""From a validated ExperimentConfig of the LQR family to its pure objects: model, gains, learners, analyses.

Control convention (as in lab/algorithms/lqr.py): cost Σ γᵗ (xᵀQx + uᵀRu) in deviations from the
equilibrium (x_eq, u_eq), Q = diag(reward.q), R = reward.r · I, u = u_eq − K (x − x_eq). Summaries and rollouts keep the RL sign: return = −cost.
The model-free learners get only `measure` (and B for HDP); the model is used here to draw
the learner's distance to the Riccati solution, which the learner itself never sees.
"""

from collections.abc import Iterator
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache

import numpy as np

from lab.algorithms import adp_lqr, lqr
from lab.algorithms.adp_lqr import weights_from_symmetric
from lab.algorithms.errors import AlgorithmError
from lab.algorithms.evaluation import Rollout, final_states_inside
from lab.algorithms.iterate import Iterate
from lab.approximators import Grid
from lab.common.colors import image_of
from lab.experiments import viewer
from lab.experiments.base import Experiment
from lab.systems.integrators import wrap_angle
from lab.systems.linear import zero_order_hold

ROA_SHAPE = (61, 41)


@lru_cache(maxsize=16)
def _gain_curve(n: int, m: int, A: bytes, B: bytes, Q: bytes, R: bytes, gammas: bytes) -> np.ndarray:
    a, b = np.frombuffer(A).reshape(n, n), np.frombuffer(B).reshape(n, m)
    q, r = np.frombuffer(Q).reshape(n, n), np.frombuffer(R).reshape(m, m)
    return np.array([lqr.discounted_dlqr(a, b, q, r, g)[0][0, 0] for g in np.frombuffer(gammas)])


LQR_LAYOUT = viewer.row(  # the LQR family's, and the MPC, PID and RL + MPC families'
    viewer.column(viewer.log_series("/diagnostics/log10_error", "‖P_j − P*‖_F"),
                  viewer.log_series("/convergence/log10_delta", "δ = ‖P_j − P_j−1‖"),
                  viewer.series("/diagnostics/spectral_radius", "spectral radius of A − BK_j"),
                  viewer.rollout("closed-loop rollout")),
    viewer.column(viewer.tensor("/lqr/P", "P_j"), viewer.tensor("/lqr/K", "K_j")),
    viewer.column(viewer.picture("/lqr/eigenvalues", "eigenvalues of A − BK_j (unit circle)"),
                  viewer.picture("/lqr/region_of_attraction", "region of attraction (green: caught)")))


def record_matrices(rec, k: int, P: np.ndarray, K: np.ndarray, eigenvalues: np.ndarray) -> None:
    """P_j, K_j and the closed-loop eigenvalues (points in the complex plane, green inside the unit circle, which is
    drawn once)."""
    if rec.first("lqr/eigenvalues/unit_circle"):
        t = np.linspace(0, 2 * np.pi, 129)
        rec.lines2d("lqr/eigenvalues/unit_circle", None, [np.column_stack([np.cos(t), -np.sin(t)])])
    rec.tensor("lqr/P", k, P, ["row", "column"])
    rec.tensor("lqr/K", k, K, ["input", "state"])
    z = np.asarray(eigenvalues)
    inside = np.abs(z) < 1
    rec.points2d("lqr/eigenvalues/closed_loop", k, np.column_stack([z.real, -z.imag]), radii=0.03,
                 colors=np.where(inside[:, None], [[40, 160, 80]], [[200, 40, 40]]))


@dataclass(eq=False)
class LQRExperiment(Experiment):
    layout = LQR_LAYOUT

    @cached_property
    def reward(self):
        return self.system.reward("quadratic", q=self.config.reward.q, r=self.config.reward.r)

    @property
    def n(self) -> int:
        return len(self.system.state_names)

    @property
    def m(self) -> int:
        return len(self.system.input_names)

    @cached_property
    def Q(self) -> np.ndarray:
        return np.diag(self.config.reward.q)

    @cached_property
    def R(self) -> np.ndarray:
        return self.config.reward.r * np.eye(self.m)

    @cached_property
    def model(self) -> tuple[np.ndarray, np.ndarray]:
        """Discrete (A, B): the plant itself if linear, else the zero-order-hold linearization at x_eq."""
        if self.system.linear:
            return self.system.A, self.system.B
        A, B = self.system.linearize(self.system.upright, np.zeros(self.m))
        return zero_order_hold(A, B, self.system.dt)

    @property
    def A(self) -> np.ndarray:
        return self.model[0]

    @property
    def B(self) -> np.ndarray:
        return self.model[1]

    @cached_property
    def optimum(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K*, P*, E*): the discounted Riccati solution the iterations converge to."""
        A, B = self.model
        return lqr.discounted_dlqr(A, B, self.Q, self.R, self.config.gamma)

    @cached_property
    def initial_gain(self) -> np.ndarray:
        g = self.config.lqr.initial_gain
        return np.array(g, float).reshape(self.m, self.n) if g else np.zeros((self.m, self.n))

    def measure(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The learners' simulator interface: apply u in x, measure the reward and the next state."""
        x_next = self.system.step(x, u)
        return self.reward(x, u, x_next), x_next

    # -- the algorithm ------------------------------------------------------------------
    def iterates(self) -> Iterator[Iterate]:
        """The registered algorithm's iterates, each annotated with its distance to the Riccati solution."""
        return (self._annotate(it) for it in super().iterates())

    def episode_starts(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """REINFORCE's episode starts: uniform over the plotting box, or all at evaluation.initial_state."""
        if self.config.online.start == "uniform":
            return rng.uniform(self.system.x_low, self.system.x_high, size=(count, self.n))
        return np.tile(np.array(self.config.evaluation.initial_state, float), (count, 1))

    def solution(self) -> Iterator[Iterate]:
        K, P, _ = self.optimum
        yield Iterate(k=1, delta=0.0, P=P, K=K)

    def vi_vs_pi(self) -> Iterator[Iterate]:
        """Riccati value iteration (P, K of the Iterate) and policy iteration side by side, one step each."""
        A, B = self.model
        vi = lqr.value_iteration(A, B, self.Q, self.R, self.config.gamma)
        pi = lqr.policy_iteration(A, B, self.Q, self.R, self.initial_gain, self.config.gamma)
        for v, p in zip(vi, pi):
            yield Iterate(k=v.k, delta=max(v.delta, p.delta), P=v.P, K=v.K,
                          diagnostics={"error_pi": p.diagnostics["error"], "gain_error_pi": self._gain_error(p.K)})

    def q_value_iteration(self, rng: np.random.Generator) -> Iterator[Iterate]:
        """Q-function value iteration from H₀ = 0 (lab/algorithms/adp_lqr.py), and beside it, where the lesson gives a
        stabilizing `lqr.initial_gain`, Q-function policy iteration from it on measurements of its own: its
        ||P_j − P*|| is the Iterate's `error_pi` (None once it has stopped, its reason in `pi_stopped`)."""
        c = self.config.lqr
        learner = dict(gamma=self.config.gamma, noise=c.noise, samples=c.samples_per_iter, state_scale=c.state_scale)
        pi_rng = np.random.default_rng(rng.integers(2**63))  # drawn first: the VI's draws are the same with or without
        vi = adp_lqr.q_value_iteration(self.measure, self.n, self.m, rng=rng, **learner)
        pi = adp_lqr.q_policy_iteration(self.measure, self.n, self.m, self.initial_gain, rng=pi_rng, **learner) \
            if c.initial_gain else None
        stopped = None
        for it in vi:
            extra: dict = {}
            if pi is not None and stopped is None:
                try:
                    p = next(pi)
                    extra = {"error_pi": float(np.linalg.norm(p.P - self.optimum[1])),
                             "gain_error_pi": self._gain_error(p.K)}
                except AlgorithmError as err:
                    stopped = str(err)
            if stopped is not None:
                extra["pi_stopped"] = stopped
            yield replace(it, diagnostics={**it.diagnostics, **extra})

    def _gain_error(self, K: np.ndarray) -> float:
        K_star = self.optimum[0]
        return float(np.linalg.norm(K - K_star) / max(float(np.linalg.norm(K_star)), 1e-300))

    def _annotate(self, it: Iterate) -> Iterate:
        """Add what the model knows: ||P_j − P*||, the relative gain error, the closed loop's spectral radius."""
        P_star = self.optimum[1]
        if it.P is None:  # a policy-gradient iterate has only K: its value matrix, where it has one
            A, B = self.model
            P = lqr.evaluate_gain(A, B, self.Q, self.R, it.K, self.config.gamma)
            it = replace(it, P=np.full_like(P_star, np.inf) if P is None else P)
        extra = {"error": float(np.linalg.norm(it.P - P_star)), "gain_error": self._gain_error(it.K),
                 "spectral_radius": float(np.abs(self.closed_loop_eigenvalues(it.K)).max())}
        return replace(it, diagnostics={**extra, **it.diagnostics})

    # -- the closed loop ---------------------------------------------------------------
    def applied_gain(self, K: np.ndarray) -> np.ndarray:
        return self.config.lqr.gain_scale * K

    def closed_loop_eigenvalues(self, K: np.ndarray) -> np.ndarray:
        """Eigenvalues of A − B s K (discrete time: stable inside the unit circle)."""
        A, B = self.model
        return np.linalg.eigvals(A - B @ self.applied_gain(K))

    def deviation(self, x: np.ndarray, x_ref: np.ndarray | None = None) -> np.ndarray:
        """x − x_ref (the equilibrium by default, or a setpoint), angles wrapped."""
        d = np.atleast_2d(x) - (self.system.upright if x_ref is None else x_ref)
        for i, unit in enumerate(self.system.state_units):
            if unit == "rad":
                d[:, i] = wrap_angle(d[:, i])
        return d

    def unsaturated_input(self, x: np.ndarray, K: np.ndarray, x_ref: np.ndarray | None = None) -> np.ndarray:
        """u_eq − s K (x − x_ref): what the regulator asks for, before the input limits."""
        return self.system.u_eq - self.deviation(x, x_ref) @ self.applied_gain(K).T

    def policy(self, K: np.ndarray, x_ref: np.ndarray | None = None):
        """u = u_eq − s K (x − x_ref), saturated to the plant's input bounds where it has them. x_ref is the
        equilibrium, or a setpoint that is one too (a hovering quadrotor's position)."""
        low, high = self.system.u_low, self.system.u_high

        def h(x: np.ndarray) -> np.ndarray:
            u = self.unsaturated_input(x, K, x_ref)
            return u if low is None else np.clip(u, low, high)

        return h

    def controller(self, it: Iterate):
        return self.policy(it.K)

    def evaluate(self, K: np.ndarray, x0=None) -> Rollout:
        return self.evaluate_iterate(Iterate(k=0, delta=0.0, K=K), x0)

    @property
    def has_region_of_attraction(self) -> bool:
        """Only a saturated or nonlinear closed loop has a region of attraction smaller than the whole space."""
        return self.n >= 2 and (self.system.u_low is not None or not self.system.linear)

    @property
    def roa_axes(self) -> tuple[int, int]:
        """The two states of the region-of-attraction slice (the plant's `roa_axes`)."""
        return tuple(self.system.roa_axes)

    @property
    def roa_box(self) -> tuple[np.ndarray, np.ndarray]:
        """The slice's extent: the plant's `roa_half_width` around the equilibrium where it has one (a region of
        attraction too small to see on the whole state box), else the state box."""
        axes = list(self.roa_axes)
        half = self.system.roa_half_width
        if half is None:
            return self.system.x_low[axes], self.system.x_high[axes]
        center = self.system.upright[axes]
        return center - np.asarray(half), center + np.asarray(half)

    @cached_property
    def roa_grid(self) -> Grid:
        return Grid(*self.roa_box, ROA_SHAPE)

    def region_of_attraction(self, policy) -> np.ndarray:
        """Which starts on the grid over `roa_axes` (other states at equilibrium) end in the goal region: (n0, n1)."""
        x0 = np.tile(self.system.upright, (len(self.roa_grid.centers), 1))
        x0[:, list(self.roa_axes)] = self.roa_grid.centers
        e = self.config.evaluation
        inside = final_states_inside(self.system, policy, x0, e.duration_s, self.goal, e.hold_s)
        return inside.reshape(ROA_SHAPE)

    # -- the scalar lesson's analyses ----------------------------------------------------
    def cost_of_gain(self, k: np.ndarray) -> np.ndarray:
        """J(k) from x₀ = initial_state (closed form of the scalar plant); inf where the discounted loop diverges."""
        x0 = self.config.evaluation.initial_state[0]
        return self.system.cost_of_gain(k, self.config.gamma, x0, q=self.config.reward.q[0], r=self.config.reward.r)

    def optimal_gain_vs_gamma(self, gammas: np.ndarray) -> np.ndarray:
        """k*(γ) of the scalar plant (the same for every run of a model: cached)."""
        A, B = self.model
        A, B, Q, R = (np.ascontiguousarray(M, float) for M in (A, B, self.Q, self.R))
        return _gain_curve(self.n, self.m, A.tobytes(), B.tobytes(), Q.tobytes(), R.tobytes(),
                           np.asarray(gammas, float).tobytes())

    def closed_loop_trajectory(self, k: float, steps: int) -> np.ndarray:
        """x_t under u = −k x from the initial state (scalar plant), t = 0 … steps."""
        a, b = self.system.a, self.system.b
        return self.config.evaluation.initial_state[0] * (a - b * k) ** np.arange(steps + 1)

    # -- what the run records ---------------------------------------------------------------
    def record_iterate(self, rec, it: Iterate) -> None:
        record_matrices(rec, it.k, it.P, it.K, self.closed_loop_eigenvalues(it.K))

    def record_final(self, rec, it: Iterate, rollout: Rollout | None = None) -> dict:
        """The summary's `lqr` entry (and the region of attraction of the final gain, where there is one)."""
        K_star, P_star, _ = self.optimum
        eig = self.closed_loop_eigenvalues(it.K)
        out = {"K": it.K.tolist(), "P": it.P.tolist(), "K_star": K_star.tolist(), "P_star": P_star.tolist(),
               "gain_scale": self.config.lqr.gain_scale,
               "closed_loop_eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
               "spectral_radius": float(np.abs(eig).max()), "stabilizing": bool(np.abs(eig).max() < 1)}
        gamma_star = self.system.stabilizing_discount(self.config.reward.q[0], self.config.reward.r)
        if gamma_star is not None:  # where discounting costs stability, where the plant knows it in closed form
            out["stabilizing_discount"] = gamma_star
        if self.has_region_of_attraction:
            inside = self.region_of_attraction(self.policy(it.K))
            img = np.where(image_of(inside)[..., None], np.array([60, 170, 90], np.uint8),
                           np.array([200, 70, 60], np.uint8))  # the starts that end in the goal green, others red
            rec.picture("lqr/region_of_attraction", img)
            out["region_of_attraction"] = {"grid": list(ROA_SHAPE), "fraction": float(inside.mean()),
                                           "state_names": [self.system.state_names[i] for i in self.roa_axes]}
        return {"lqr": out}

    def named_parameters(self, it: Iterate) -> dict[str, list]:
        """P and K, and Lewis's names for them: the critic's weights W_V on the quadratic monomials
        (V(x) = W_Vᵀφ(x) = xᵀPx) and the actor's W_u (u = W_uᵀσ(x) = −Kx, σ(x) = x)."""
        named = super().named_parameters(it)
        if it.P is not None and it.K is not None:
            named.update(W_V=weights_from_symmetric(np.asarray(it.P)).tolist(), W_u=(-np.asarray(it.K)).tolist())
        return named

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        K_star, P_star, _ = self.optimum
        out = {"P_star": P_star, "K_star": K_star}
        if it is not None:
            out.update(P=it.P, K=it.K, K_applied=self.applied_gain(it.K))
        return out

