"""Plants: one file each, batch-vectorized numpy models (the planning model), registered by name.

Adding a plant: its file here (a `Plant` subclass, lab/systems/base.py), its MJCF in
lab/assets/mjcf/NAME.xml if the page animates it, and one `register` line below.
"""

from lab.systems.acrobot import Acrobot
from lab.systems.aircraft import Aircraft
from lab.systems.base import Binding, Plant, TargetFunction
from lab.systems.cartpole import CartPole
from lab.systems.cleaning_robot import CleaningRobot
from lab.systems.double_integrator import DoubleIntegrator
from lab.systems.pendulum import Pendulum
from lab.systems.planar_quadrotor import PlanarQuadrotor
from lab.systems.quadrotor import Quadrotor
from lab.systems.rosenbrock import Rosenbrock
from lab.systems.scalar import Scalar

PLANTS: dict[str, type[Plant] | type[TargetFunction]] = {}


def register(cls: type[Plant] | type[TargetFunction]) -> type[Plant] | type[TargetFunction]:
    """Add a plant class under its `name` (the config's `system`)."""
    if cls.name in PLANTS:
        raise ValueError(f"plant {cls.name!r} is registered twice")
    PLANTS[cls.name] = cls
    return cls


def unregister(name: str) -> None:
    PLANTS.pop(name, None)


for _cls in (CleaningRobot, Pendulum, Rosenbrock, Scalar, Aircraft, DoubleIntegrator, CartPole, PlanarQuadrotor,
             Acrobot, Quadrotor):
    register(_cls)

__all__ = ["PLANTS", "Binding", "Plant", "TargetFunction", "register", "unregister"]
