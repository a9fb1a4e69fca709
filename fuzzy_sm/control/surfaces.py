"""Subsystem sliding surfaces of the hierarchical controllers (docs/controllers/hierarchical_smc.md §3).

A surface supplies the three things the hierarchical law needs of it:

* ``value(e, e_dot)``: ``s``;
* ``factor(e_dot)``: ``phi = ds/d(e_dot)``, the weight with which the subsystem's
  acceleration (and so its estimation errors) enters ``s_dot``; it multiplies the
  adaptive laws of that subsystem;
* ``equivalent_term(e_dot)``: the term of the equivalent control that makes
  ``s_dot = 0`` once divided by ``phi``, written without dividing by anything that
  can vanish.

Linear (HFSMC, AFHSMC): ``s = e_dot + c e``, ``phi = 1``, term ``c e_dot``.

Nonsingular terminal (AFHTSMC, paper 000 eq. (5)): ``s = e_dot^(p/q) + c e`` with odd
``q`` and ``1 < p/q < 2`` (``9/7``), ``phi = (p/q) |e_dot|^((p-q)/q)``, term
``(c q/p) e_dot^((2q-p)/q)`` (``(c/gamma) e_dot^(5/7)``): from ``s_dot = 0``,
``c e_dot / (gamma e_dot^(gamma-1)) = (c/gamma) e_dot^(2-gamma)``. Only positive powers
of ``e_dot`` appear, so nothing is singular as ``e_dot -> 0`` (hierarchical_smc.md §3.4). The
conventional terminal surface ``e_dot + c e^(q/p)`` (paper 000 eq. (2)) would need
``|e|^(-2/9)`` and is not implemented.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np


def real_power(z, numerator: int, denominator: int):
    """The real value of ``z^(numerator/denominator)`` for an odd denominator (hierarchical_smc.md §3.3).

    The real ``denominator``-th root ``sign(z) |z|^(1/q)`` raised to the integer
    numerator: odd numerators keep the sign (``z^(9/7)``, ``z^(5/7)``), even ones give
    ``|z|^(p/q) >= 0`` (``z^(2/7)``). ``np.power`` of a negative float with a
    fractional exponent would return ``nan``.
    """
    if denominator % 2 == 0:
        raise ValueError(f"z^({numerator}/{denominator}) has no real value for z < 0: the denominator must be odd")
    # Always numpy's array kernel: for a scalar, numpy's pow rounds differently in the last
    # bit (measured: 5 % of values), which would make a simulation in a batch differ from
    # the same simulation alone.
    magnitude = np.power(np.abs(np.atleast_1d(z)), numerator / denominator).reshape(np.shape(z))[()]
    return magnitude if numerator % 2 == 0 else np.sign(z) * magnitude


class LinearSurface:
    """``s = e_dot + c e`` (hierarchical_smc.md §3.1)."""

    kind = "linear"

    def __init__(self, slope: float):
        self.c = float(slope)

    def value(self, e, e_dot):
        return e_dot + self.c * e

    def factor(self, e_dot):
        return 1.0

    def equivalent_term(self, e_dot):
        return self.c * e_dot

    def __repr__(self):
        return f"s = e_dot + {self.c:g} e"


class TerminalSurface:
    """Nonsingular terminal ``s = e_dot^(p/q) + c e`` with odd ``q`` and ``1 < p/q < 2`` (hierarchical_smc.md §3.2)."""

    kind = "terminal"

    def __init__(self, slope: float, p: int = 9, q: int = 7):
        gamma = Fraction(p, q)
        if q % 2 == 0 or not 1 < gamma < 2 or gamma.denominator % 2 == 0:
            raise ValueError(f"the terminal exponent p/q = {p}/{q} needs an odd q and 1 < p/q < 2")
        self.c, self.p, self.q = float(slope), p, q
        self.gamma = p / q

    def value(self, e, e_dot):
        return real_power(e_dot, self.p, self.q) + self.c * e

    def factor(self, e_dot):
        """``phi = gamma |e_dot|^(gamma - 1)``: ``(9/7) |e_dot|^(2/7)`` for 9/7."""
        return self.gamma * real_power(e_dot, self.p - self.q, self.q)

    def equivalent_term(self, e_dot):
        """``(c / gamma) e_dot^(2 - gamma)``: ``(7c/9) e_dot^(5/7)`` for 9/7."""
        return (self.c / self.gamma) * real_power(e_dot, 2 * self.q - self.p, self.q)

    def __repr__(self):
        return f"s = e_dot^({self.p}/{self.q}) + {self.c:g} e"
