"""The error to the exact Q* as the grid refines: the consistency of an approximator, measured (lab/experiments/exact.py)."""

from lab.experiments.exact import Comparison, order, reference
from lab.experiments.q import QExperiment
from lab.spec.config import make_config

CONSISTENCY_GRIDS = ((11, 7), (21, 11), (41, 21), (81, 41), (161, 81))  # triangles: fuzzy Q-iteration, Q-learning
DENSE_CONSISTENCY_GRIDS = ((5, 3), (9, 5), (15, 9), (21, 13))  # RBFs: a dense least-squares problem per grid


def consistency_grids(config) -> tuple[tuple[int, int], ...]:
    return DENSE_CONSISTENCY_GRIDS if config.approximator.type == "rbf" else CONSISTENCY_GRIDS


def consistency(config, grids=None) -> dict:
    """The lesson's algorithm run to its own stopping rule on each grid (same problem and settings otherwise), each
    final iterate measured against the exact Q*: the number of basis functions N, ‖Q̂ − Q*‖∞ and ‖V̂ − V*‖∞ per
    grid, and the measured order p of ‖V̂ − V*‖∞ ≈ C·N^p. (A job for a worker: seconds, not a page's frame.)"""
    data = config.model_dump(mode="json")
    grids = grids or consistency_grids(config)
    sizes, errors_q, errors_v = [], [], []
    for grid in grids:
        data["approximator"]["grid"] = list(grid)
        exp = QExperiment(make_config(data))
        for it in exp.iterates():
            if exp.done(it):
                break
        e = Comparison(exp, reference(exp)).errors(it.theta)
        sizes.append(exp.basis.n_features)
        errors_q.append(e["error_q"])
        errors_v.append(e["error_v"])
    return {"grids": [list(g) for g in grids], "sizes": sizes, "error_q": errors_q, "error_v": errors_v,
            "order": order(sizes, errors_v)}
