"""Plants: one file each, batch-vectorized numpy models (the planning model), registered by name.

Adding a plant: its file here (a `Plant` subclass, lab/systems/base.py), its MJCF in
lab/assets/mjcf/NAME.xml if the page animates it, and one entry in the tuple below.
"""

from lab.common.names import Registry
from lab.systems.acrobot import Acrobot
from lab.systems.aircraft import Aircraft
from lab.systems.base import Binding, Plant, TargetFunction
from lab.systems.cart import Cart
from lab.systems.cartpole import CartPole
from lab.systems.cleaning_robot import CleaningRobot
from lab.systems.double_integrator import DoubleIntegrator
from lab.systems.oscillating_masses import OscillatingMasses
from lab.systems.pendulum import Pendulum
from lab.systems.planar_quadrotor import PlanarQuadrotor
from lab.systems.quadrotor import Quadrotor
from lab.systems.rosenbrock import Rosenbrock
from lab.systems.scalar import Scalar
from lab.systems.wheeled_pendulum import WheeledPendulum

PLANTS = Registry("plant")  # the config's `system` → the plant's class
for _cls in (CleaningRobot, Pendulum, Rosenbrock, Scalar, Aircraft, DoubleIntegrator, CartPole, PlanarQuadrotor,
             Acrobot, Quadrotor, WheeledPendulum, OscillatingMasses, Cart):
    PLANTS.add(_cls)

__all__ = ["PLANTS", "Binding", "Plant", "TargetFunction"]
