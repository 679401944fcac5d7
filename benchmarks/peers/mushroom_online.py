"""Peer: MushroomRL 1.10.2's SARSA with linear function approximation on the lab's pendulum.

The same problem and features as the lab's row "SARSA, tile coding 8 × (8×8)": the lab's numpy
pendulum (one state per step, `Pendulum.step_one`), Ts = 5 ms, 600-step episodes from uniform
starts, actions −3, 0, 3 V, γ = 0.98, 8 tilings of 8 × 8 tiles, ε-greedy with ε = 0.1, α = 0.3 / 8.
MushroomRL's SARSALambdaContinuous with λ = 0 is plain SARSA on a LinearApproximator. Run in its
own venv (it pins an older numpy). Prints one JSON line: environment steps per second, learning included.
"""

import json
import time

import numpy as np
from mushroom_rl.algorithms.value import SARSALambdaContinuous
from mushroom_rl.approximators.parametric import LinearApproximator
from mushroom_rl.core import Core, Environment, MDPInfo
from mushroom_rl.features import Features
from mushroom_rl.features.tiles import Tiles
from mushroom_rl.policy import EpsGreedy
from mushroom_rl.utils import spaces
from mushroom_rl.utils.parameters import Parameter

from lab.systems.pendulum import Pendulum

ACTIONS = (-3.0, 0.0, 3.0)


class LabPendulum(Environment):
    def __init__(self):
        self.plant = Pendulum()
        self.rng = np.random.default_rng(0)
        info = MDPInfo(spaces.Box(self.plant.x_low, self.plant.x_high), spaces.Discrete(3), 0.98, 600, self.plant.dt)
        super().__init__(info)

    def reset(self, state=None):
        self._state = self.rng.uniform(self.plant.x_low, self.plant.x_high) if state is None else np.asarray(state)
        return self._state

    def step(self, action):
        u = ACTIONS[int(action[0])]
        x = self._state
        reward = -(5 * x[0] ** 2 + 0.1 * x[1] ** 2) - u * u
        self._state = np.array(self.plant.step_one(x, u))
        return self._state, reward, False, {}


def main() -> None:
    mdp = LabPendulum()
    np.random.seed(0)
    tilings = Tiles.generate(8, [8, 8], mdp.plant.x_low, mdp.plant.x_high)
    features = Features(tilings=tilings)
    params = dict(input_shape=(features.size,), output_shape=(3,), n_actions=3)
    agent = SARSALambdaContinuous(mdp.info, EpsGreedy(epsilon=Parameter(0.1)), LinearApproximator,
                                  learning_rate=Parameter(0.3 / 8), lambda_coeff=0.0, features=features,
                                  approximator_params=params)
    core = Core(agent, mdp)
    steps = 60 * 600
    t0 = time.perf_counter()
    core.learn(n_steps=steps, n_steps_per_fit=1, quiet=True)
    seconds = time.perf_counter() - t0
    print(json.dumps({"mushroom_sarsa_steps_per_s": steps / seconds}))


if __name__ == "__main__":
    main()
