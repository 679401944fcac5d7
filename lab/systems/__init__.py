"""Plants: one file each, batch-vectorized numpy models (the planning model)."""

from lab.systems.acrobot import Acrobot
from lab.systems.aircraft import Aircraft
from lab.systems.cartpole import CartPole
from lab.systems.cleaning_robot import CleaningRobot
from lab.systems.double_integrator import DoubleIntegrator
from lab.systems.pendulum import Pendulum
from lab.systems.planar_quadrotor import PlanarQuadrotor
from lab.systems.quadrotor import Quadrotor
from lab.systems.rosenbrock import Rosenbrock
from lab.systems.scalar import Scalar

SYSTEMS = {cls.name: cls for cls in (CleaningRobot, Pendulum, Rosenbrock, Scalar, Aircraft, DoubleIntegrator, CartPole,
                                            PlanarQuadrotor, Acrobot, Quadrotor)}
