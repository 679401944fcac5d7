"""The pendulum's swing-up NMPC in do-mpc (its default: orthogonal collocation, IPOPT), the lab's problem: stage
cost T_c (5 α̃² + 0.1 α̇² + u²) with α̃ wrapped, the terminal x̃ᵀPx̃, |u| ≤ 3, T_c = 0.05 s, from hanging down for 4 s
on the same RK4 plant. Prints one JSON line: per horizon, the median and max seconds per step and when it got up.
Run by benchmarks/mpc.py --peers in its own venv; argv: JSON {"params": {...}, "P": [[...]], "horizons": [...]}."""

import json
import sys
import time
import warnings

import casadi as ca
import numpy as np

warnings.filterwarnings("ignore")
import do_mpc  # noqa: E402


def main() -> None:
    spec = json.loads(sys.argv[1])
    p, P, period = spec["params"], np.array(spec["P"]), 0.05

    def accel(a, w, u, sin):
        return (p["m"] * p["g"] * p["l"] * sin(a) - p["b"] * w - p["K"] ** 2 / p["R"] * w + p["K"] / p["R"] * u) / p["J"]

    def plant_step(x, u, dt=0.005):  # the lab's plant: RK4 at 5 ms, α wrapped
        f = lambda x: np.array([x[1], accel(x[0], x[1], u, np.sin)])  # noqa: E731
        k1 = f(x); k2 = f(x + dt / 2 * k1); k3 = f(x + dt / 2 * k2); k4 = f(x + dt * k3)  # noqa: E702
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return np.array([(x[0] + np.pi) % (2 * np.pi) - np.pi, x[1]])

    out = {}
    for N in spec["horizons"]:
        model = do_mpc.model.Model("continuous")
        a, w = model.set_variable("_x", "alpha"), model.set_variable("_x", "alpha_dot")
        u = model.set_variable("_u", "u")
        model.set_rhs("alpha", w)
        model.set_rhs("alpha_dot", accel(a, w, u, ca.sin))
        model.setup()
        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon, mpc.settings.t_step, mpc.settings.store_full_solution = N, period, False
        mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0}
        wrapped = ca.atan2(ca.sin(a), ca.cos(a))
        d = ca.vertcat(wrapped, w)
        mpc.set_objective(lterm=period * (5 * wrapped**2 + 0.1 * w**2 + u**2), mterm=ca.mtimes([d.T, P, d]))
        mpc.set_rterm(u=0.0)
        mpc.bounds["lower", "_u", "u"], mpc.bounds["upper", "_u", "u"] = -3.0, 3.0
        mpc.setup()
        x = np.array([-np.pi, 0.0])
        mpc.x0 = x
        mpc.set_initial_guess()
        times, up = [], None
        for k in range(80):
            t0 = time.perf_counter()
            u0 = float(np.ravel(mpc.make_step(x.reshape(2, 1)))[0])
            times.append(time.perf_counter() - t0)
            for _ in range(10):
                x = plant_step(x, u0)
            if up is None and abs(x[0]) <= 0.3 and abs(x[1]) <= 3.0:
                up = (k + 1) * period
        out[str(N)] = {"median_s": float(np.median(times)), "max_s": float(max(times)), "time_up_s": up}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
