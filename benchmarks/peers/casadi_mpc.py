"""The double integrator's MPC (N = 10, 20, 50) in CasADi's Opti with IPOPT, as do-mpc builds it (its default
solver): the problem built once, each step's x̂ set as a parameter, warm-started from the last solution.
Prints one JSON line: seconds per step for each N. Run by benchmarks/mpc.py --peers in its own venv."""

import json
import time

import casadi as ca
import numpy as np

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[1.0], [0.5]])
P = np.array([[2.7009, 2.0518], [2.0518, 3.0909]])  # overwritten from the argument when given


def controller(N: int, P: np.ndarray):
    opti = ca.Opti()
    x, u, x0 = opti.variable(2, N + 1), opti.variable(1, N), opti.parameter(2)
    cost = 0
    for k in range(N):
        cost += ca.sumsqr(x[:, k]) + ca.sumsqr(u[:, k])
        opti.subject_to(x[:, k + 1] == A @ x[:, k] + B @ u[:, k])
    cost += ca.mtimes([x[:, N].T, P, x[:, N]])
    opti.minimize(cost)
    opti.subject_to(x[:, 0] == x0)
    opti.subject_to(opti.bounded(-1, u, 1))
    opti.subject_to(opti.bounded(-5, ca.vec(x[:, 1:]), 5))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    return opti, x, u, x0


def main() -> None:
    import sys

    P_dare = np.array(json.loads(sys.argv[1])) if len(sys.argv) > 1 else P
    out = {}
    for N in (10, 20, 50):
        opti, x, u, x0 = controller(N, P_dare)
        state, times = np.array([-4.0, 3.5]), []
        for _ in range(30):
            opti.set_value(x0, state)
            t0 = time.perf_counter()
            sol = opti.solve()
            times.append(time.perf_counter() - t0)
            opti.set_initial(x, sol.value(x))
            opti.set_initial(u, sol.value(u))
            state = A @ state + B[:, 0] * float(np.atleast_1d(sol.value(u))[0])
        out[f"casadi_ipopt_{N}"] = float(np.median(times))
        out[f"casadi_final_{N}"] = [float(v) for v in state]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
