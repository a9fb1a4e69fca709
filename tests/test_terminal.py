"""Terminal sliding surfaces and AFHTSMC (docs/controllers/hierarchical_smc.md §3, §13)."""

import math

import numpy as np
import pytest

from fuzzy_sm.control import HierarchicalFuzzySMC, TerminalSurface, real_power
from fuzzy_sm.control.hierarchical import InitialParameters, LearningRates, ProjectionBounds, SurfaceConfig
from fuzzy_sm.fuzzy import FuzzyBasis, Triangular
from fuzzy_sm.plants import load
from fuzzy_sm.sim.references import ReferenceSample


@pytest.mark.parametrize("z", [-2.5, -1.0, -0.3, 0.0, 0.3, 1.0, 2.5])
def test_fractional_powers_of_the_documented_table(z):
    # hierarchical_smc.md §3.3: e^(9/7) and e^(5/7) keep the sign, e^(2/7) = |e|^(2/7) >= 0
    assert real_power(z, 9, 7) == pytest.approx(math.copysign(abs(z) ** (9 / 7), z), abs=0)
    assert real_power(z, 5, 7) == pytest.approx(math.copysign(abs(z) ** (5 / 7), z), abs=0)
    assert real_power(z, 2, 7) == pytest.approx(abs(z) ** (2 / 7), abs=0)
    assert real_power(z, 2, 7) >= 0
    # e^(2/7) e^(5/7) = e
    assert real_power(z, 2, 7) * real_power(z, 5, 7) == pytest.approx(z, rel=1e-14, abs=1e-300)


def test_fractional_powers_never_return_nan():
    z = np.linspace(-5, 5, 1001)
    for p in (9, 5, 2):
        assert np.isfinite(real_power(z, p, 7)).all()
    with pytest.raises(ValueError, match="odd"):
        real_power(-1.0, 1, 2)


def test_derivative_of_the_terminal_power():
    # d/de e^(9/7) = (9/7) e^(2/7), for both signs
    h = 1e-7
    for z in (-1.7, -0.2, 0.4, 2.0):
        numeric = (real_power(z + h, 9, 7) - real_power(z - h, 9, 7)) / (2 * h)
        assert numeric == pytest.approx(9 / 7 * real_power(z, 2, 7), rel=1e-7)


def test_fractional_powers_are_continuous_at_zero():
    for p in (9, 5, 2):
        assert abs(real_power(1e-12, p, 7)) < 1e-3 and abs(real_power(-1e-12, p, 7)) < 1e-3
        assert real_power(0.0, p, 7) == 0.0


def test_terminal_surface_factor_is_ds_de_dot_and_term_solves_s_dot_zero():
    surface = TerminalSurface(2.0)
    h = 1e-7
    for e_dot in (-1.3, -0.05, 0.2, 1.1):
        numeric = (surface.value(0.3, e_dot + h) - surface.value(0.3, e_dot - h)) / (2 * h)
        assert surface.factor(e_dot) == pytest.approx(numeric, rel=1e-7)
        # s_dot = c e_dot + phi e_ddot = 0  <=>  e_ddot = -c e_dot / phi = -term
        assert surface.equivalent_term(e_dot) == pytest.approx(2.0 * e_dot / surface.factor(e_dot), rel=1e-12)


@pytest.mark.parametrize("p, q", [(9, 8), (7, 7), (15, 7), (5, 7)])
def test_invalid_terminal_exponents_are_rejected(p, q):
    with pytest.raises(ValueError):
        TerminalSurface(1.0, p, q)


def afhtsmc(plant, d_min=0.2):
    sets = [Triangular(c, 1.0) for c in range(-3, 4)]
    controller = HierarchicalFuzzySMC(
        plant, 1e-3, [2, 1], -1.1, 20.0, 0.03, FuzzyBasis([sets] * 4, [(-3, 3)] * 4), LearningRates(),
        InitialParameters(), ProjectionBounds(d_min=d_min), SurfaceConfig(kind="terminal"), reaching_gain=5.0)
    controller.reset()
    return controller


@pytest.fixture(scope="module")
def plant():
    return load("cartpole")[1]


def test_equivalent_control_stays_finite_as_e_dot_vanishes(plant):
    controller = afhtsmc(plant)
    reference = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    for e_dot in (1e-3, 1e-9, 1e-300, 0.0, -1e-300, -1e-9):
        x = np.array([0.2, e_dot, -0.1, e_dot])
        controller.reset()
        u = controller.compute(0.0, x, reference)
        assert np.isfinite(u).all() and np.isfinite(controller.signals).all()
        assert abs(u[0]) < 1e3


def test_terminal_factor_weights_the_adaptive_laws(plant):
    controller = afhtsmc(plant)
    reference = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    x = np.array([0.2, -0.3, 0.1, 0.5])
    xi = controller.basis(x)
    before = controller.approximators.theta.copy()
    controller.compute(0.0, x, reference)
    S = controller.signals[controller.signal_names.index("S")]
    phi = 9 / 7 * np.abs(np.array([-0.3, 0.5])) ** (2 / 7)
    expected_f = 1e-3 * 0.5 * S * np.array([-1.1, 1.0]) * phi
    np.testing.assert_allclose((controller.approximators.theta - before)[:2], expected_f[:, None] * xi, rtol=1e-12)


def test_guard_holds_the_estimated_gain_at_or_beyond_d_min(plant):
    controller = afhtsmc(plant, d_min=0.2)
    rng = np.random.default_rng(0)
    reference = ReferenceSample(np.zeros(2), np.zeros(2), np.zeros(2))
    sat = lambda z: np.clip(z / 0.03, -1, 1)  # noqa: E731
    active = 0
    for _ in range(200):
        controller.reset()
        b1, b2 = rng.uniform(0.05, 3, 2)
        controller.approximators.theta[2] = b1  # b_hat1 (f_hat = rho_hat = w_hat = 0)
        controller.approximators.theta[3] = b2  # b_hat2
        x = rng.uniform(-0.5, 0.5, 4)
        u = controller.compute(0.0, x, reference)[0]
        D = -1.1 * b1 + b2
        assert controller.signals[controller.signal_names.index("D_hat")] == pytest.approx(D, rel=1e-12)
        # the layered law by hand, terminal surfaces (hierarchical_smc.md eq. (17))
        s1 = real_power(x[1], 9, 7) + 2 * x[0]
        s2 = real_power(x[3], 9, 7) + 1 * x[2]
        S = -1.1 * s1 + s2
        u_eq1 = -(2 * 7 / 9 * real_power(x[1], 5, 7) + 5 * sat(s1)) / b1
        u_eq2 = -(1 * 7 / 9 * real_power(x[3], 5, 7) + 5 * sat(s2)) / b2
        numerator = -1.1 * b1 * u_eq2 + b2 * u_eq1 + 20 * S
        assert u == pytest.approx(u_eq1 + u_eq2 - numerator / min(D, -0.2), rel=1e-10, abs=1e-10)
        effective = numerator / (u_eq1 + u_eq2 - u)  # the denominator the law used
        assert effective <= -0.2 * (1 - 1e-9)
        active += D > -0.2
    assert 20 < active < 180  # both sides of the guard were exercised
