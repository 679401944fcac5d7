"""Fit several approximators to the same samples of a function and compare them.

For each approximator f̂: fit on the training points (x_s, f(x_s)), then report
the validation error MSE = (1/|G|) Σ_{x ∈ G} (f̂(x) − f(x))² on a grid G.
Linear ones are fitted by least squares, θ = argmin Σ_s (φ(x_s)ᵀθ − f(x_s))².
Source: Buşoniu, lecture notes on approximate RL, Part II (the Rosenbrock example).
"""

from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from lab.algorithms.iterate import Iterate


def run(target: Callable, models: dict[str, Callable[[], Any]], x_train: np.ndarray,
        x_valid: np.ndarray, other_draws: Sequence[np.ndarray] = ()) -> Iterator[Iterate]:
    """Yield one iterate per approximator: delta = its validation MSE, values = f̂ on the validation grid.

    other_draws: more training sets of the same size; each approximator is fitted on every one too, and its
    validation MSE over all the draws (x_train's included) is given as a median with its range: how much of a
    difference between two approximators is the luck of one random draw."""
    y_train, y_valid = target(x_train), target(x_valid)
    for k, (name, make) in enumerate(models.items(), start=1):
        model = make().fit(x_train, y_train)
        values = model(x_valid)
        mse = float(np.mean((values - y_valid) ** 2))
        train = float(np.mean((model(x_train) - y_train) ** 2))
        diagnostics = {"validation_mse": mse, "training_mse": train}
        if len(other_draws):
            mses = [mse] + [float(np.mean((make().fit(x, target(x))(x_valid) - y_valid) ** 2)) for x in other_draws]
            diagnostics.update(draws=len(mses), median_validation_mse=float(np.median(mses)),
                               min_validation_mse=min(mses), max_validation_mse=max(mses))
        yield Iterate(k=k, delta=mse, theta=model.theta, label=name, values=values, diagnostics=diagnostics)
