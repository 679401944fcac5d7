"""Peer: MushroomRL 1.10.2's LSPI on the same 7500 pendulum transitions, Gaussian RBF 11×11, 3 actions.

Run in its own venv (it pins an older numpy); the transitions come from the lab's numpy
pendulum (importable: lab.systems needs numpy only). MushroomRL's own `fit` loops until
||Δw|| ≤ ε, which never happens here (the weights oscillate), so this times its feature
computation and then 10 iterations of its loop body, built from its own functions
(Features, get_action_features, LinearApproximator). Prints one JSON line.
"""

import json
import time

import numpy as np
from mushroom_rl.approximators.parametric import LinearApproximator
from mushroom_rl.features import Features, get_action_features
from mushroom_rl.features.basis import GaussianRBF

from lab.systems.pendulum import Pendulum

p = Pendulum()
rng = np.random.default_rng(0)
actions = np.array([-3.0, 0.0, 3.0])
x = rng.uniform(p.x_low, p.x_high, size=(7500, 2))
a = rng.integers(3, size=7500)
x_next = p.step(x, actions[a][:, None])
r = -(5 * x[:, 0] ** 2 + 0.1 * x[:, 1] ** 2) - actions[a] ** 2

phi = Features(basis_list=GaussianRBF.generate([11, 11], p.x_low, p.x_high))
t0 = time.perf_counter()
phi_s, phi_ns = phi(x), phi(x_next)
t_features = time.perf_counter() - t0

n = phi_s.shape[1]
approximator = LinearApproximator(input_shape=(n,), output_shape=(3,))
phi_sa = get_action_features(phi_s, a.reshape(-1, 1), 3)
iterations = 10
t1 = time.perf_counter()
for _ in range(iterations):
    q = approximator.predict(phi_ns)
    next_action = np.argmax(q, axis=1).reshape(-1, 1)
    tmp = phi_sa - 0.98 * get_action_features(phi_ns, next_action, 3)
    A = phi_sa.T.dot(tmp)
    b = phi_sa.T.dot(r).reshape(-1, 1)
    w = np.linalg.solve(A, b).ravel() if np.linalg.matrix_rank(A) == A.shape[1] else np.linalg.pinv(A).dot(b).ravel()
    approximator.set_weights(w)
t_iter = (time.perf_counter() - t1) / iterations
print(json.dumps({"mushroom_features": t_features, "mushroom_iter": t_iter}))
