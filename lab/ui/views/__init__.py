"""Lesson views, registered by name: what a lesson draws in the scene and in its own panel.

A lesson TOML may name its view (`view = "balance"`); otherwise the page shows the default view
of its algorithm's registry entry (lab/spec/registry.py). Adding a view: its module here (a `View`
subclass, lab/ui/views/base.py) and one line in VIEWS.
"""

from lab.ui.views.acrobot import AcrobotDesignView
from lab.ui.views.approximation import ApproximationView
from lab.ui.views.balance import BalanceView, QuadrotorView
from lab.ui.views.base import ORDER, AnimatedPlantView, View
from lab.ui.views.cleaning_robot import CleaningRobotView
from lab.ui.views.curse import CurseView
from lab.ui.views.lqr import LQRView, ScalarLQRView
from lab.ui.views.mpc import MPCView
from lab.ui.views.nmpc import NMPCView
from lab.ui.views.online import ActorCriticView, NetworkView, OnlineView
from lab.ui.views.pid import PIDView
from lab.ui.views.rl_mpc import RLMPCView
from lab.ui.views.state_space import StateSpaceView
from lab.ui.views.wheeled import WheeledView

VIEWS: dict[str, type[View]] = {  # a lesson's `view` → the view's class
    "state_space": StateSpaceView,
    "cleaning_robot": CleaningRobotView,
    "approximation": ApproximationView,
    "acrobot_design": AcrobotDesignView,
    "online": OnlineView,
    "actor_critic": ActorCriticView,
    "lqr": LQRView,
    "scalar_lqr": ScalarLQRView,
    "balance": BalanceView,
    "quadrotor": QuadrotorView,
    "curse": CurseView,
    "network": NetworkView,
    "wheeled": WheeledView,
    "mpc": MPCView,
    "rl_mpc": RLMPCView,
    "pid": PIDView,
    "nmpc": NMPCView,
}


def view_name(lesson, config) -> str:
    """The lesson's own view, else its algorithm's default."""
    return lesson.view or config.spec.view


def view_for(session, lesson, config) -> View:
    name = view_name(lesson, config)
    if name not in VIEWS:
        raise ValueError(f"{lesson.path.name}: view {name!r} is not a view of the page; allowed: {', '.join(VIEWS)}")
    return VIEWS[name](session, lesson, config)


__all__ = ["ORDER", "VIEWS", "AnimatedPlantView", "View", "view_for", "view_name"]
