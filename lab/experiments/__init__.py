"""Experiments: from a validated config to the pure objects that run it, one module per family.

`make_experiment(config)` picks the class its algorithm's registry entry names (lab/spec/registry.py).
A new family's experiment: a module here (a subclass of `base.Experiment`) and one line below.
"""

from importlib import import_module

from lab.experiments.base import (
    Experiment,
    Slice,
    default_slice,
    record_map_axes,
    slice_grid,
)
from lab.spec.config import ExperimentConfig

# family key → the module and class of its experiment, imported when a run of it is made (the wheeled study's
# imports alone, scipy.integrate and the optimal trajectories, cost a `lab run` of any other lesson 0.14 s)
EXPERIMENTS: dict[str, str] = {
    "q": "lab.experiments.q:QExperiment",
    "approximation": "lab.experiments.approximation:ApproximationExperiment",
    "lqr": "lab.experiments.lqr:LQRExperiment",
    "swing_up": "lab.experiments.swing_up:SwingUpExperiment",
    "study": "lab.experiments.study:StudyExperiment",
    "network": "lab.experiments.network:NetworkExperiment",
    "wheeled": "lab.experiments.wheeled:WheeledStudyExperiment",
    "mpc": "lab.experiments.mpc:MPCExperiment",
    "rl_mpc": "lab.experiments.rl_mpc:RLMPCExperiment",
    "pid": "lab.experiments.pid:PIDExperiment",
    "nmpc": "lab.experiments.nmpc:NMPCExperiment",
}


def experiment_class(key: str) -> type[Experiment]:
    """The experiment class of a family's key (EXPERIMENTS: 'module:Class'), imported when first asked for."""
    module, name = EXPERIMENTS[key].split(":")
    return getattr(import_module(module), name)


def make_experiment(config: ExperimentConfig) -> Experiment:
    """The experiment of a config: its algorithm's experiment class (the family's, or the algorithm's own) built on it."""
    return experiment_class(config.spec.experiment_key)(config)


def __getattr__(name: str) -> type[Experiment]:
    """`from lab.experiments import QExperiment`: an experiment class by its name, imported then."""
    for key, target in EXPERIMENTS.items():
        if target.endswith(f":{name}"):
            return experiment_class(key)
    raise AttributeError(f"module 'lab.experiments' has no attribute {name!r}")


def _reference_return(exp):
    from lab.experiments.reference import reference_return

    return reference_return(exp)


def _exact_reference(exp):
    """The exact Q*'s maps and bounds for the page (lab/experiments/exact.py), None when the run does not compare with it."""
    return None if exp.comparison is None else exp.comparison.page_data()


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
