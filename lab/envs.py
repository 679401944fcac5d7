"""The lab's plants as Gymnasium environments (`lab/Pendulum-v0`, `lab/Acrobot-v0`, `lab/CartPole-v0`,
`lab/PlanarQuadrotor-v0`, `lab/Quadrotor-v0`), for students' own RL code.

Each environment steps the same batch-vectorized numpy model the lessons plan with, one state at a
time, and pays the reward of a lesson: `import lab.envs` registers them, then
`gymnasium.make("lab/Pendulum-v0")`. This module is the only one that imports gymnasium.
"""

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lab.systems import Acrobot, CartPole, Pendulum, PlanarQuadrotor, Quadrotor


class PlantEnv(gym.Env):
    """A plant with continuous input u ∈ [u_low, u_high] in its physical unit (Gymnasium's checker recommends a
    normalized [−1, 1] action space; the lab keeps volts and newtons); the observation is the state itself."""

    metadata = {"render_modes": []}

    def __init__(self, system, reward, obs_low, obs_high):
        self.system, self.reward = system, reward
        self.observation_space = spaces.Box(np.asarray(obs_low, np.float64), np.asarray(obs_high, np.float64),
                                            dtype=np.float64)
        self.action_space = spaces.Box(system.u_low.astype(np.float32), system.u_high.astype(np.float32),
                                       dtype=np.float32)
        self.state = None

    def initial_state(self) -> np.ndarray:
        """A state to start an episode from, drawn with the environment's generator (`self.np_random`)."""
        raise NotImplementedError

    def terminated(self, x: np.ndarray) -> bool:
        """The episode has ended in this state (the pole has fallen, the body has left its box); False by default."""
        return False

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.state = self.initial_state()
        return self.state.copy(), {}

    def step(self, action):
        x = self.state[None]
        u = np.clip(np.asarray(action, np.float64).reshape(1, -1), self.system.u_low, self.system.u_high)
        x_next = self.system.step(x, u)
        r = float(self.reward(x, u, x_next)[0])
        self.state = x_next[0]
        return self.state.copy(), r, self.terminated(self.state), False, {}


class PendulumEnv(PlantEnv):
    """The DC-motor pendulum swing-up: starts hanging down at rest; reward −xᵀdiag(5, 0.1)x − u² (lesson 3)."""

    def __init__(self, render_mode=None):
        p = Pendulum()
        super().__init__(p, p.reward("quadratic", q=(5.0, 0.1), r=1.0), p.x_low, p.x_high)

    def initial_state(self) -> np.ndarray:
        return np.array([-np.pi, 0.0])


class CartPoleEnv(PlantEnv):
    """The cart-pole balance task: starts within ±0.05 of upright (as Gymnasium's), ends beyond |x| > 2.4 m or
    |θ| > 12°; continuous force in [−10, 10] N; reward of the LQR lesson, −xᵀdiag(1, 10, 1, 1)x − 0.1 F²."""

    def __init__(self, render_mode=None):
        p = CartPole()
        high = np.array([4.8, np.pi, np.inf, np.inf])
        super().__init__(p, p.reward("quadratic", q=(1.0, 10.0, 1.0, 1.0), r=0.1), -high, high)

    def initial_state(self) -> np.ndarray:
        return self.np_random.uniform(-0.05, 0.05, size=4)

    def terminated(self, x: np.ndarray) -> bool:
        return bool(abs(x[0]) > 2.4 or abs(x[1]) > np.deg2rad(12))


class PlanarQuadrotorEnv(PlantEnv):
    """Hover the planar quadrotor: starts within ±0.1 m and ±0.1 rad of hover at rest; ends if it flips over
    (|φ| > π/2) or leaves the 2-m box; thrusts T₁, T₂ ∈ [0, 0.15] N; reward −(x − x_eq)ᵀQ(x − x_eq) − 1000 ‖u − u_hover‖²."""

    def __init__(self, render_mode=None):
        p = PlanarQuadrotor()
        high = np.array([np.inf, np.inf, np.pi, np.inf, np.inf, np.inf])
        super().__init__(p, p.reward("quadratic", q=(10.0, 10.0, 1.0, 1.0, 1.0, 0.1), r=1000.0), -high, high)

    def initial_state(self) -> np.ndarray:
        return np.concatenate([self.np_random.uniform(-0.1, 0.1, size=3), np.zeros(3)])

    def terminated(self, x: np.ndarray) -> bool:
        return bool(abs(x[2]) > np.pi / 2 or abs(x[0]) > 2 or abs(x[1]) > 2)


class AcrobotEnv(PlantEnv):
    """The acrobot swing-up with the reference's default sparse reward: −1 per step until the tip is above the
    line one link length over the pivot (−cos θ₁ − cos(θ₁ + θ₂) > 1), which ends the episode; starts within ±0.1
    of hanging down at rest (as Gymnasium's); continuous elbow torque in [−1, 1] N m."""

    def __init__(self, render_mode=None):
        p = Acrobot()
        super().__init__(p, self.sparse, p.x_low, p.x_high)

    @staticmethod
    def tip_height(x: np.ndarray) -> np.ndarray:
        return -np.cos(x[..., 0]) - np.cos(x[..., 0] + x[..., 1])

    def sparse(self, x, u, x_next):
        """Sutton and Barto's reward: 0 once the tip is above the line one link length over the hinge, −1 before."""
        return np.where(self.tip_height(x_next) > 1.0, 0.0, -1.0)

    def initial_state(self) -> np.ndarray:
        return self.np_random.uniform(-0.1, 0.1, size=4)

    def terminated(self, x: np.ndarray) -> bool:
        return bool(self.tip_height(x) > 1.0)  # the goal reached


class QuadrotorEnv(PlantEnv):
    """Hover the 3-D quadrotor: starts within ±0.1 m and ±0.1 rad of hover at rest; ends if it tilts past 1 rad
    or leaves the 2-m box; thrusts T₁…T₄ ∈ [0, 0.15] N; reward of the hover lesson (Q on 12 states, r = 1000)."""

    def __init__(self, render_mode=None):
        p = Quadrotor()
        high = np.array([np.inf] * 3 + [np.pi] * 3 + [np.inf] * 6)
        super().__init__(p, p.reward("quadratic", q=(10.0,) * 3 + (1.0,) * 6 + (0.1,) * 3, r=1000.0), -high, high)

    def initial_state(self) -> np.ndarray:
        return np.concatenate([self.np_random.uniform(-0.1, 0.1, size=6), np.zeros(6)])

    def terminated(self, x: np.ndarray) -> bool:
        return bool(np.abs(x[4:6]).max() > 1.0 or np.abs(x[:3]).max() > 2)


ENVIRONMENTS = {"lab/Pendulum-v0": (PendulumEnv, 600), "lab/Acrobot-v0": (AcrobotEnv, 500),
                "lab/CartPole-v0": (CartPoleEnv, 500),
                "lab/PlanarQuadrotor-v0": (PlanarQuadrotorEnv, 1000), "lab/Quadrotor-v0": (QuadrotorEnv, 1000)}

for env_id, (cls, steps) in ENVIRONMENTS.items():
    if env_id not in gym.registry:
        gym.register(id=env_id, entry_point=f"{__name__}:{cls.__name__}", max_episode_steps=steps)
