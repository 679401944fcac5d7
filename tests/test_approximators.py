"""Approximators: exactness, partition of unity, least squares in the span."""

import numpy as np
import pytest

from lab.approximators import (
    MLP,
    RBF,
    Grid,
    Interpolation,
    LinearModel,
    LocalLinearRegression,
    Tabular,
)
from lab.systems import Rosenbrock


@pytest.mark.parametrize("shape", [(5,), (7, 4), (3, 4, 5)])
def test_interpolation_reproduces_multilinear_functions_exactly(rng, shape):
    d = len(shape)
    grid = Grid(-np.ones(d), 2 * np.ones(d), shape)
    # f(x) = Σ_S c_S ∏_{i∈S} x_i: any multilinear function (one coefficient per subset of axes)
    subsets = [np.array(bits, bool) for bits in np.ndindex(*(2,) * d)]
    coef = rng.normal(size=len(subsets))

    def f(x):
        return sum(c * np.prod(np.where(s, x, 1.0), axis=1) for c, s in zip(coef, subsets))

    basis = Interpolation(grid)
    theta = f(grid.centers)  # interpolation: θ_i = f(c_i)
    x = rng.uniform(-1, 2, size=(500, d))
    np.testing.assert_allclose(basis.features(x) @ theta, f(x), atol=1e-12)
    np.testing.assert_allclose(basis.q(x, theta[:, None])[:, 0], f(x), atol=1e-12)


def test_interpolation_is_a_partition_of_unity_with_kronecker_centers(rng):
    grid = Grid(np.array([-np.pi, -5.0]), np.array([np.pi, 5.0]), (9, 5))
    basis = Interpolation(grid)
    phi = basis.features(rng.uniform([-4, -6], [4, 6], size=(300, 2)))  # also outside the box: clipped
    np.testing.assert_allclose(np.asarray(phi.sum(axis=1)).ravel(), 1.0)
    assert phi.min() >= 0 and phi.getnnz(axis=1).max() <= 4
    np.testing.assert_allclose(basis.features(grid.centers).toarray(), np.eye(grid.size), atol=1e-12)


def test_normalized_rbfs_sum_to_one(rng):
    basis = RBF(Grid(np.array([0.0, 0.0]), np.array([1.0, 2.0]), (6, 4)), width=0.7)
    phi = basis.features(rng.uniform(-0.5, 2.5, size=(400, 2)))
    np.testing.assert_allclose(phi.sum(axis=1), 1.0)
    assert np.all(phi > 0)


def test_normalized_rbfs_far_from_every_center_are_the_nearest_centers_feature_not_nan():
    """Where every Gaussian underflows (a state far outside the box: exp(−z²) = 0 for z > 27), the normalized
    features are their limit, 1 at the nearest center: on a 3 × 2 grid over [0, 1]², x = (−100, 0.9) is nearest
    to the center (0, 1), feature 0 · 2 + 1 = 1; a state just inside keeps its Gaussians."""
    basis = RBF(Grid(np.array([0.0, 0.0]), np.array([1.0, 1.0]), (3, 2)), width=0.7)
    far = basis.features(np.array([[-100.0, 0.9], [0.4, 0.2]]))
    np.testing.assert_array_equal(far[0], [0, 1, 0, 0, 0, 0])
    assert np.all(far[1] > 0) and far[1].sum() == pytest.approx(1.0)
    np.testing.assert_array_equal(basis.features_one(np.array([-100.0, 0.9])), far[0])
    from lab.compiled.online import basis_record, weights

    record = basis_record(basis)
    cols, w = np.zeros(basis.n_features, np.int64), np.zeros(basis.n_features)
    weights(record, np.array([-100.0, 0.9]), cols, w, np.zeros(2))
    np.testing.assert_array_equal(w, far[0])  # the compiled features agree there


@pytest.mark.parametrize("kind", ["tabular", "interpolation", "rbf"])
def test_least_squares_recovers_theta_in_the_span(rng, kind):
    grid = Grid(np.array([-1.0, -1.0]), np.array([1.0, 1.0]), (5, 4))
    basis = {"tabular": Tabular, "interpolation": Interpolation, "rbf": RBF}[kind](grid)
    theta = rng.normal(size=basis.n_features)
    x = rng.uniform(-1, 1, size=(2000, 2))
    fitted = LinearModel(basis).fit(x, basis.features(x) @ theta)
    np.testing.assert_allclose(fitted.theta, theta, atol=1e-8)


def test_tabular_maps_to_the_nearest_center():
    basis = Tabular(Grid(np.array([0.0]), np.array([5.0]), (6,)))
    np.testing.assert_array_equal(basis.index(np.array([[0.0], [1.4], [1.6], [5.0], [9.0]])), [0, 1, 2, 5, 5])


def test_local_linear_regression_is_exact_on_linear_functions(rng):
    low, high = np.array([-2.0, -1.0]), np.array([2.0, 3.0])
    x = rng.uniform(low, high, size=(200, 2))
    f = lambda z: 3 * z[:, 0] - 2 * z[:, 1] + 0.5  # noqa: E731
    llr = LocalLinearRegression(low, high, k=5).fit(x, f(x))
    q = rng.uniform(low, high, size=(50, 2))
    np.testing.assert_allclose(llr(q), f(q), atol=1e-9)


def test_approximators_on_rosenbrock_rank_as_expected(rng):
    """The MLP fits the banana far better than 6 × 6 grids; LLR in between; all are finite and deterministic."""
    f = Rosenbrock()
    x = np.random.default_rng(0).uniform(f.x_low, f.x_high, size=(200, 2))
    v = f.validation_grid(31)
    mse = lambda m: np.mean((m.fit(x, f(x))(v) - f(v)) ** 2)  # noqa: E731
    g = Grid(f.x_low, f.x_high, (6, 6))
    errors = {
        "interpolation": mse(LinearModel(Interpolation(g))),
        "rbf": mse(LinearModel(RBF(g))),
        "llr": mse(LocalLinearRegression(f.x_low, f.x_high, 5)),
        "mlp": mse(MLP(f.x_low, f.x_high, 10, 500, seed=0)),
    }
    assert errors["mlp"] < 20 < errors["llr"] < min(errors["interpolation"], errors["rbf"])
    assert mse(MLP(f.x_low, f.x_high, 10, 500, seed=0)) == errors["mlp"]


def test_mlp_training_error_never_increases():
    f = Rosenbrock()
    x = np.random.default_rng(1).uniform(f.x_low, f.x_high, size=(100, 2))
    mlp = MLP(f.x_low, f.x_high, hidden=5, epochs=100, seed=3).fit(x, f(x))
    assert np.all(np.diff(mlp.loss) <= 0) and mlp.loss[-1] < 0.1 * mlp.loss[0]


def test_grid_rejects_too_few_points():
    with pytest.raises(ValueError, match="at least 2"):
        Grid(np.zeros(2), np.ones(2), (1, 5))
