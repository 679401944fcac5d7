"""Plants: one file each, batch-vectorized numpy models (the planning model)."""

from lab.systems.cleaning_robot import CleaningRobot
from lab.systems.pendulum import Pendulum
from lab.systems.rosenbrock import Rosenbrock

SYSTEMS = {cls.name: cls for cls in (CleaningRobot, Pendulum, Rosenbrock)}
