"""Fuzzy core: membership functions, the Kronecker basis, adaptive approximators with projection."""

import itertools
import math

import numpy as np
import pytest

from fuzzy_sm.fuzzy import (
    AdaptiveApproximators,
    FuzzyBasis,
    Gaussian,
    Sigmoid,
    Triangular,
)

SIGMA_001 = 1 / math.sqrt(2)
SETS_001 = [Sigmoid(-2, -5), Gaussian(-1.5, SIGMA_001), Gaussian(-0.5, SIGMA_001),
            Gaussian(0.5, SIGMA_001), Gaussian(1.5, SIGMA_001), Sigmoid(2, 5)]
SETS_000 = [Triangular(c, 1.0) for c in (-3, -2, -1, 0, 1, 2, 3)]


def test_membership_values():
    z = np.array([-2.0, -1.5, 0.0, 2.0, 3.0])
    assert Gaussian(-1.5, SIGMA_001)(-1.5) == 1.0
    np.testing.assert_allclose(Gaussian(-1.5, SIGMA_001)(z), np.exp(-(z + 1.5) ** 2), rtol=1e-13)
    # paper 001's shoulders: NB = 1/(1 + exp(5 (z + 2))), PB = 1/(1 + exp(-5 (z - 2)))
    np.testing.assert_allclose(Sigmoid(-2, -5)(z), 1 / (1 + np.exp(5 * (z + 2))), rtol=1e-14)
    np.testing.assert_allclose(Sigmoid(2, 5)(z), 1 / (1 + np.exp(-5 * (z - 2))), rtol=1e-14)
    assert Sigmoid(2, 5)(2.0) == 0.5
    np.testing.assert_allclose(Triangular(0, 1)(np.array([-1.5, -0.5, 0, 0.25, 1])), [0, 0.5, 1, 0.75, 0])


def test_sigmoid_never_overflows():
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        values = Sigmoid(0, 5)(np.array([-1e6, 1e6]))
    assert values[0] < 1e-20 and values[1] == 1.0


@pytest.mark.parametrize("bad", [lambda: Gaussian(0, 0), lambda: Triangular(0, -1), lambda: Sigmoid(0, 0)])
def test_membership_rejects_degenerate_parameters(bad):
    with pytest.raises(ValueError):
        bad()


def naive_basis(partitions, x):
    """The textbook form of paper 001 eq. (6)-(8): product over inputs, normalised over all rules."""
    products = np.array([np.prod([partitions[i][k](x[i]) for i, k in enumerate(rule)])
                         for rule in itertools.product(*(range(len(p)) for p in partitions))])
    return products / products.sum()


@pytest.mark.parametrize("partitions", [[SETS_001] * 4, [SETS_000] * 4,
                                        [SETS_001[:3], SETS_000, [Gaussian(0, 1), Gaussian(1, 2)]]])
def test_kronecker_basis_equals_naive_product_form(partitions):
    basis = FuzzyBasis(partitions)
    rng = np.random.default_rng(1)
    for x in rng.uniform(-4, 4, (25, len(partitions))):
        np.testing.assert_allclose(basis(x), naive_basis(partitions, x), rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("sets, rules", [(SETS_001, 1296), (SETS_000, 2401)])
def test_basis_is_a_partition_of_unity(sets, rules):
    basis = FuzzyBasis([sets] * 4, [(-3, 3)] * 4 if sets is SETS_000 else None)
    assert basis.n_rules == rules
    x = np.random.default_rng(2).uniform(-10, 10, (500, 4))  # far outside the universe too
    xi = basis(x)
    assert xi.shape == (500, rules)
    assert np.all(xi >= 0)
    np.testing.assert_allclose(xi.sum(axis=-1), 1.0, rtol=0, atol=1e-12)


def test_basis_is_batch_first():
    basis = FuzzyBasis([SETS_001] * 4)
    x = np.random.default_rng(3).normal(size=(3, 5, 4))
    batched = basis(x)
    assert batched.shape == (3, 5, 1296)
    np.testing.assert_array_equal(batched[1, 2], basis(x[1, 2]))


def test_triangular_basis_is_sparse_and_clipped():
    basis = FuzzyBasis([SETS_000] * 4, [(-3, 3)] * 4)
    xi = basis(np.array([0.3, -1.7, 5.0, -9.0]))
    assert np.count_nonzero(xi) == 4  # two sets active on each of the first two inputs, one on the clipped ones
    np.testing.assert_array_equal(basis(np.array([0.3, -1.7, 3.0, -3.0])), xi)


def approximators(initial=(0.0, 5.0), radius=(1e4, 1e4), floor=(-np.inf, 0.05)):
    return AdaptiveApproximators(FuzzyBasis([SETS_001] * 2), initial, radius, floor)


def test_constant_parameters_give_constant_estimates():
    approx = approximators(initial=(-1.5, 5.0))
    xi = approx.basis(np.random.default_rng(4).normal(size=(100, 2)))
    np.testing.assert_allclose(approx.estimate(xi), np.broadcast_to([-1.5, 5.0], (100, 2)), rtol=1e-14)


def test_update_is_an_euler_step_when_projection_is_inactive():
    approx = approximators()
    xi = approx.basis(np.array([0.2, -0.4]))
    before = approx.theta.copy()
    approx.update(np.array([3.0, -2.0]), xi, dt=1e-3)
    np.testing.assert_allclose(approx.theta, before + 1e-3 * np.array([3.0, -2.0])[:, None] * xi, rtol=1e-15)
    np.testing.assert_allclose(approx.norms, np.linalg.norm(approx.theta, axis=-1), rtol=1e-14)


def test_projection_keeps_parameters_inside_the_ball():
    approx = approximators(radius=(2.0, 1e4))
    rng = np.random.default_rng(5)
    for _ in range(200):
        xi = approx.basis(rng.normal(size=2))
        approx.update(np.array([5e3, 0.0]), xi, dt=1e-2)
        assert np.linalg.norm(approx.theta[0]) <= 2.0 * (1 + 1e-12)
    assert np.linalg.norm(approx.theta[0]) == pytest.approx(2.0, rel=1e-12)  # it got there


def test_projection_keeps_theta_b_at_or_above_delta():
    approx = approximators()
    rng = np.random.default_rng(6)
    for _ in range(300):
        xi = approx.basis(rng.normal(size=2))
        approx.update(np.array([0.0, -5e3]), xi, dt=1e-2)  # drives theta_b down hard
        assert approx.theta[1].min() >= 0.05
        assert approx.estimate(xi)[1] >= 0.05 - 1e-12  # so b_hat never falls below delta
    assert approx.theta[1].min() == 0.05


def test_batch_members_adapt_independently():
    approx = approximators()
    approx.reset((2,))
    x = np.array([[0.1, 0.2], [-1.0, 0.5]])
    approx.update(np.array([[1.0, 0.0], [0.0, 0.0]]), approx.basis(x), dt=1.0)
    single = approximators()
    single.update(np.array([1.0, 0.0]), single.basis(x[0]), dt=1.0)
    np.testing.assert_array_equal(approx.theta[0], single.theta)
    np.testing.assert_array_equal(approx.theta[1], approximators().theta)
