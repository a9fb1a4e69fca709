"""Metrics against signals with known integrals."""

import math

import numpy as np
import pytest

from fuzzy_sm import metrics

T = 5.0
t = np.linspace(0, T, 50001)  # dt = 1e-4: trapezoid error ~ dt^2 / 12


def test_integrals_of_a_decaying_exponential():
    e = np.exp(-t)
    assert metrics.iae(t, e) == pytest.approx(1 - math.exp(-T), rel=1e-8)
    assert metrics.iae(t, -e) == pytest.approx(1 - math.exp(-T), rel=1e-8)
    assert metrics.itae(t, e) == pytest.approx(1 - (T + 1) * math.exp(-T), rel=1e-8)
    assert metrics.ise(t, e) == pytest.approx((1 - math.exp(-2 * T)) / 2, rel=1e-8)
    assert metrics.rmse(e) == pytest.approx(math.sqrt((1 - math.exp(-2 * T)) / (2 * T)), rel=1e-4)


def test_settling_time_is_the_last_exit_from_the_band():
    e = np.exp(-t)
    assert metrics.settling_time(t, e, 0.01) == pytest.approx(math.log(100), abs=1e-4)
    assert metrics.settling_time(t, 0.001 * e, 0.01) == 0.0
    assert metrics.settling_time(t, np.ones_like(t), 0.01) is None  # never settles


def test_overshoot_of_a_damped_oscillation():
    zeta, wn = 0.3, 4.0
    wd = wn * math.sqrt(1 - zeta**2)
    e = -np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))  # unit step error
    assert metrics.overshoot(e) == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-4)
    assert metrics.overshoot(np.exp(-t)) == 0.0
    assert metrics.overshoot(np.zeros(3)) is None


def test_control_metrics():
    u = 3 * np.sin(2 * np.pi * t)  # five periods
    m = metrics.control_metrics(t, u)
    assert m["isv"] == pytest.approx(9 * T / 2, rel=1e-8)
    assert m["max_abs"] == pytest.approx(3.0, rel=1e-6)
    assert m["chattering"] == pytest.approx(4 * 3 * 5 / T, rel=1e-6)  # total variation 12 per period
