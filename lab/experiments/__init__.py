"""Experiments: from a validated config to the pure objects that run it, one module per family.

`make_experiment(config)` picks the class its algorithm's registry entry names (lab/registry.py).
A new family's experiment: a module here (a subclass of `base.Experiment`) and one line below.
"""

from lab.config import ExperimentConfig
from lab.experiments.approximation import ApproximationExperiment
from lab.experiments.base import (
    Experiment,
    Slice,
    default_slice,
    record_map_axes,
    slice_grid,
)
from lab.experiments.lqr import LQRExperiment
from lab.experiments.mpc import MPCExperiment
from lab.experiments.network import NetworkExperiment
from lab.experiments.nmpc import NMPCExperiment
from lab.experiments.pid import PIDExperiment
from lab.experiments.q import QExperiment
from lab.experiments.rl_mpc import RLMPCExperiment
from lab.experiments.study import StudyExperiment
from lab.experiments.swing_up import SwingUpExperiment
from lab.experiments.wheeled import WheeledStudyExperiment

EXPERIMENTS: dict[str, type[Experiment]] = {
    "q": QExperiment,
    "approximation": ApproximationExperiment,
    "lqr": LQRExperiment,
    "swing_up": SwingUpExperiment,
    "study": StudyExperiment,
    "network": NetworkExperiment,
    "wheeled": WheeledStudyExperiment,
    "mpc": MPCExperiment,
    "rl_mpc": RLMPCExperiment,
    "pid": PIDExperiment,
    "nmpc": NMPCExperiment,
}


def make_experiment(config: ExperimentConfig) -> Experiment:
    return EXPERIMENTS[config.spec.experiment_key](config)


def _reference_return(exp):
    from lab.experiments.reference import reference_return

    return reference_return(exp)


def _exact_reference(exp):
    """The exact Q*'s maps and bounds for the page (lab/exact.py), None when the run does not compare with it."""
    comparison = getattr(exp, "comparison", None)
    return None if comparison is None else comparison.page_data()


# What a page may ask a run's worker to evaluate once (View.extras): name → function of the experiment.
def _mpc_policy_map(exp):
    """MPC's first input and clipped LQR's over the state box (one QP per point, lab/experiments/mpc.py)."""
    return exp.policy_map()


def _rl_mpc_baselines(exp):
    """The nominal MPCs' scores and closed loops (OSQP at every step, lab/experiments/rl_mpc.py)."""
    return exp.baselines


def _pid_analysis(exp):
    """python-control's transfer functions, margins and linear responses of the PID loops (lab/experiments/pid.py)."""
    return exp.analysis


EXTRAS = {"reference_return": _reference_return, "exact_reference": _exact_reference,
          "mpc_policy_map": _mpc_policy_map, "rl_mpc_baselines": _rl_mpc_baselines, "pid_analysis": _pid_analysis}


__all__ = ["EXPERIMENTS", "EXTRAS", "ApproximationExperiment", "Experiment", "LQRExperiment", "QExperiment", "Slice",
           "SwingUpExperiment", "default_slice", "make_experiment", "record_map_axes", "slice_grid"]
