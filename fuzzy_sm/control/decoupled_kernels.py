"""Compiled per-step laws of paper 003's decoupled controllers (the surface and the TET2FNN control).

Like :mod:`.kernels`: one call per control step for a batch, simulations one after
another, arrays and scalars only; :mod:`.decoupled` keeps the numpy reference
(docs/performance.md). The surface's constants travel in one float array indexed
by the names below (:func:`surface_constants`).
"""

from __future__ import annotations

import numpy as np

from ..fuzzy.type2_kernels import tet2fnn_learn_step
from .kernels import clipped, njit

PAPER, C1, C2, CC, PHI2, PHIC, LU, SWITCH, SIGN, ANALYTIC = range(10)


def surface_constants(surface) -> np.ndarray:
    """The constants of a :class:`~.decoupled.DecoupledSurface` as the kernels take them."""
    config = surface.config
    return np.array([surface.kind == "paper", surface.c1, surface.c2, surface.cc, surface.phi2, surface.phic,
                     surface.lu, config.switch, config.sign, surface.analytic], dtype=float)


@njit
def decoupled_surface(x, k):
    """``(s1, s2, s_c, lambda, G2, Gc)`` of one state ``x`` (``(6,)``), as :class:`~.decoupled.DecoupledSurface`."""
    s2 = k[C2] * x[2] + x[3]
    sc = k[CC] * x[4] + x[5]
    if k[PAPER] == 0.0:
        level = s2 / k[PHI2] + sc / k[PHIC]
        linear = abs(level) < 1.0
        lam = k[LU] * clipped(level)
        G2 = k[LU] / k[PHI2] if linear else 0.0
        Gc = k[LU] / k[PHIC] if linear else 0.0
    else:
        sigma, pole2 = k[SIGN], abs(s2) > k[SWITCH]
        level = s2 / k[PHI2] if pole2 else sc / k[PHIC]
        linear = abs(level) < 1.0
        lam = sigma * clipped(level) * k[LU]
        G2 = sigma * k[LU] / k[PHI2] if (pole2 and linear) else 0.0
        Gc = sigma * k[LU] / k[PHIC] if (not pole2 and linear) else 0.0
    if k[ANALYTIC] == 0.0:
        G2, Gc = 0.0 * G2, 0.0 * Gc
    s1 = k[C1] * (x[0] - lam) + x[1]
    return s1, s2, sc, lam, G2, Gc


@njit
def tet2fnn_control_step(x, surface, use_nn, scales, rates, sign, clamp, dt, zeta, eps, sets, weights, xi,
                         u, signals):
    """Paper 003's TET2FNN + robust compensator (:class:`~.decoupled.TET2FNNControl`), one step for a batch.

    Shapes: ``x`` ``(B, 6)``; ``sets`` ``(B, 7, 3, n_q)``, ``weights`` ``(B, 2, n_q, 1)``
    and ``xi`` ``(B,)`` advance in place; ``u`` ``(B,)`` and ``signals`` ``(B, 7)``
    (``s1, s2, s_c, lambda, u_nn, u_rc, Xi``) are written. ``surface``, ``scales``, ``rates``,
    ``sign``, ``dt``, ``zeta`` and ``eps`` carry the batch axis (one row per simulation).
    """
    A, out = np.empty(3), np.empty(1)
    for b in range(x.shape[0]):
        s1, s2, sc, lam, _, _ = decoupled_surface(x[b], surface[b])
        if eps[b] == 0.0:
            switching = 1.0 if s1 > 0.0 else (-1.0 if s1 < 0.0 else s1)  # np.sign (0 and NaN stay)
        else:
            switching = clipped(s1 / eps[b])
        u_rc = -sign[b] * xi[b] * switching
        u_nn = 0.0 * s1
        if use_nn:
            A[0], A[1], A[2] = s1 / scales[b, 0], s2 / scales[b, 1], sc / scales[b, 2]
            for p in range(3):
                A[p] = clipped(A[p])
            tet2fnn_learn_step(A, s1 * sign[b], sets[b], weights[b], rates[b], clamp, out)
            u_nn = out[0]
        signal = signals[b]
        signal[0], signal[1], signal[2], signal[3], signal[4], signal[5], signal[6] = s1, s2, sc, lam, u_nn, u_rc, xi[b]
        xi[b] = xi[b] + dt[b] * zeta[b] * abs(s1)
        u[b] = u_nn + u_rc


@njit
def decoupled_smc_step(x, surface, K, phi, floor, f, g, u, signals):
    """Paper 003's classical decoupled SMC (:class:`~.decoupled.DecoupledSMC`), one step for a batch.

    ``f``, ``g`` ``(B, 3)`` are the model's ``f, b`` at ``x`` (from the analytic plant);
    ``u`` ``(B,)`` and ``signals`` ``(B, 5)`` (``s1, s2, s_c, lambda, D``) are written;
    ``|D|`` is kept at least ``floor``; ``surface`` ``(B, 10)``, ``K`` and ``phi`` ``(B,)`` carry the batch axis.
    """
    for b in range(x.shape[0]):
        xb = x[b]
        k = surface[b]
        s1, s2, sc, lam, G2, Gc = decoupled_surface(xb, k)
        c1 = k[C1]
        D = g[b, 0] - c1 * (G2 * g[b, 1] + Gc * g[b, 2])
        if abs(D) < floor:
            D = -floor if D < 0.0 else floor
        numerator = (-c1 * xb[1] - f[b, 0] + c1 * (G2 * (k[C2] * xb[3] + f[b, 1]) + Gc * (k[CC] * xb[5] + f[b, 2]))
                     - K[b] * clipped(s1 / phi[b]))
        signal = signals[b]
        signal[0], signal[1], signal[2], signal[3], signal[4] = s1, s2, sc, lam, D
        u[b] = numerator / D
