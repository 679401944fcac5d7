"""Tile coding: one active tile per tiling, offsets that refine the resolution, and fits that improve with tilings."""

import numpy as np
import pytest

from lab.approximators.linear import least_squares
from lab.approximators.tiles import TileCoding


def test_each_state_activates_one_tile_per_tiling_and_the_features_sum_to_one(rng):
    tc = TileCoding([-np.pi, -10], [np.pi, 10], (8, 6), tilings=4)
    x = rng.uniform([-4, -12], [4, 12], size=(500, 2))  # some outside the box: clipped
    phi = tc.features(x)
    assert phi.shape == (500, 4 * 9 * 7)
    np.testing.assert_allclose(np.asarray(phi.sum(axis=1)).ravel(), 1.0)
    cols, _ = tc.weights(x)
    assert np.all(cols // tc.per_tiling == np.arange(4))  # tile t of row n lies in tiling t's block
    theta = rng.normal(size=(tc.n_features, 3))
    np.testing.assert_allclose(tc.q(x, theta), phi @ theta)


def test_offsets_split_a_tile_of_one_tiling_into_finer_cells():
    """Two points in the same tile of tiling 0 are told apart by a shifted tiling; T tilings give T cells per tile."""
    tc = TileCoding([0.0], [1.0], (4,), tilings=4)
    x = np.linspace(0.0, 0.2499, 400)[:, None]  # inside tile 0 of tiling 0
    cols, _ = tc.weights(x)
    assert len(np.unique(cols[:, 0])) == 1
    assert len({tuple(c) for c in cols}) == 4


def test_fit_of_a_smooth_function_improves_with_more_tilings(rng):
    f = lambda x: np.sin(3 * x[:, 0]) * np.cos(2 * x[:, 1])  # noqa: E731
    x = rng.uniform(-1, 1, size=(4000, 2))
    x_val = rng.uniform(-1, 1, size=(2000, 2))
    errors = []
    for tilings in (1, 4, 16):
        tc = TileCoding([-1, -1], [1, 1], (6, 6), tilings=tilings)
        theta = least_squares(tc.features(x), f(x), ridge=1e-6)
        errors.append(np.mean((tc.features(x_val) @ theta - f(x_val)) ** 2))
    assert errors[0] > 2 * errors[1] > 4 * errors[2]


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="one tile count"):
        TileCoding([0, 0], [1, 1], (4,), tilings=2)


@pytest.mark.slow
def test_lspi_with_tile_coding_swings_the_pendulum_up(tmp_path):
    from lab.lessons import resolve
    from lab.runs.runner import run_lesson

    config = resolve("pendulum-lspi").experiment_config(
        {"approximator.type": "tiles", "approximator.grid": [8, 8], "approximator.tilings": 8})
    summary = run_lesson("pendulum-lspi", config, tmp_path, show_progress=False).summary
    assert summary["evaluation"]["success"] and summary["evaluation"]["time_to_goal_s"] < 2.0
