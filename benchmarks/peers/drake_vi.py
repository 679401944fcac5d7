"""Peer: Drake's FittedValueIteration (barycentric mesh) on the DC-motor pendulum, as Underactuated uses it.

Run in its own venv (benchmarks/peers/run_peers.sh). Prints one JSON line:
{"drake_41": seconds, "drake_41_iterations": n, "drake_201": seconds, "drake_201_iterations": n}.
"""

import json
import math
import time

import numpy as np
from pydrake.symbolic import Variable, sin
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import DynamicProgrammingOptions, FittedValueIteration
from pydrake.systems.primitives import SymbolicVectorSystem

J, m, g, l, b, K, R = 1.91e-4, 0.055, 9.81, 0.042, 3e-6, 0.0536, 9.5
TS = 0.005


def pendulum():
    x = [Variable("alpha"), Variable("alpha_dot")]
    u = [Variable("u")]
    f = [x[1], (m * g * l * sin(x[0]) - b * x[1] - K**2 / R * x[1] + K / R * u[0]) / J]
    return SymbolicVectorSystem(state=x, input=u, dynamics=f)


def solve(n_alpha, n_speed):
    plant = pendulum()
    simulator = Simulator(plant)
    options = DynamicProgrammingOptions()
    options.discount_factor = 0.98
    options.convergence_tol = 1e-5
    options.periodic_boundary_conditions = [DynamicProgrammingOptions.PeriodicBoundaryCondition(0, -math.pi, math.pi)]
    iterations = [0]
    options.visualization_callback = lambda it, mesh, J, P: iterations.__setitem__(0, it)
    state_grid = [set(np.linspace(-math.pi, math.pi, n_alpha)), set(np.linspace(-15 * math.pi, 15 * math.pi, n_speed))]
    input_grid = [set([-3.0, -1.0, 0.0, 1.0, 3.0])]

    def cost(context):
        x = context.get_continuous_state_vector().CopyToVector()
        u = plant.get_input_port(0).Eval(context)
        return (5 * x[0] ** 2 + 0.1 * x[1] ** 2 + u[0] ** 2) / TS  # Drake multiplies by the time step

    t0 = time.perf_counter()
    FittedValueIteration(simulator, cost, state_grid, input_grid, TS, options)
    return time.perf_counter() - t0, iterations[0]


if __name__ == "__main__":
    t41, k41 = min(solve(41, 21) for _ in range(3))
    t201, k201 = solve(201, 101)
    print(json.dumps({"drake_41": t41, "drake_41_iterations": k41, "drake_201": t201, "drake_201_iterations": k201}))
