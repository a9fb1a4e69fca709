"""The TET2FNN's forward pass, gradients and learning step as one compiled kernel (one network).

The same network as :class:`fuzzy_sm.fuzzy.type2.TET2FNN`, whose numpy code is the
reference (docs/performance.md). Parameters travel packed: ``sets`` ``(7, n_p, n_q)``
holds ``m, v, lam_up, lam_lo, b, a_up, a_lo`` (:data:`SET_GROUPS`, in this order) and
``weights`` ``(2, n_q, n_k)`` holds ``omega, chi``; ``rates`` ``(9,)`` follows
:data:`fuzzy_sm.fuzzy.type2.GROUPS`.
"""

from __future__ import annotations

import math

import numpy as np

from .kernels import njit

SET_GROUPS = ("m", "v", "lam_up", "lam_lo", "b", "a_up", "a_lo")
M, V, LAM_UP, LAM_LO, B, A_UP, A_LO = range(7)
OMEGA, CHI = 0, 1
_T_FLOOR, _GAP_FLOOR = 1e-9, 1e-12  # as in type2.py


@njit
def _clip(value, low, high):
    """``np.clip`` of one value (NaN stays NaN)."""
    if value != value:
        return value
    return min(max(value, low), high)


@njit
def _elliptic(theta, lam):
    t = abs(theta)
    if t < 1.0:
        return (1.0 - t**lam) ** (1.0 / lam)
    return 0.0


@njit
def _elliptic_derivatives(theta, lam, mu):
    """``(d mu/d Theta, d mu/d lam)`` of one unit, zero outside the support (type2.py)."""
    t = abs(theta)
    if not t < 1.0:
        return 0.0, 0.0
    tc = _clip(t, _T_FLOOR, 1.0)
    t_lam = tc**lam
    gap = max(1.0 - t_lam, _GAP_FLOOR)
    sign = 1.0 if theta > 0.0 else (-1.0 if theta < 0.0 else 0.0)
    d_theta = -sign * tc ** (lam - 1.0) * gap ** (1.0 / lam - 1.0)
    d_lam = mu * (-math.log(gap) / lam**2 - t_lam * math.log(tc) / (lam * gap))
    return d_theta, d_lam


@njit
def _wavelet(z):
    """``(psi(z), psi'(z))`` with ``psi(z) = z exp(-z^2/2)``."""
    g = math.exp(-0.5 * z * z)
    return z * g, (1.0 - z * z) * g


@njit
def tet2fnn_learn_step(A, g_scale, sets, weights, rates, clamp, u):
    """Forward pass at inputs ``A`` (``(n_p,)``) into ``u`` (``(n_k,)``), then one learning step.

    The step is gradient descent on ``1/2 s^2`` with ``g_k = g_scale = s sign(ds/du)``
    (:meth:`TET2FNN.learn`), every gradient taken at the forward pass's parameters,
    then the bounds (:meth:`TET2FNN.apply_bounds`) when ``clamp``. ``sets`` and
    ``weights`` are advanced in place; ``rates`` is zero for a group that does not learn.
    """
    n_p, n_q, n_k = sets.shape[1], sets.shape[2], weights.shape[2]
    theta, z_up, z_lo = np.empty((n_p, n_q)), np.empty((n_p, n_q)), np.empty((n_p, n_q))
    mu_up, mu_lo = np.empty((n_p, n_q)), np.empty((n_p, n_q))
    S_up, S_lo = 0.0, 0.0
    for p in range(n_p):
        for q in range(n_q):
            theta[p, q] = (A[p] - sets[M, p, q]) / sets[V, p, q]
            mu_up[p, q] = _elliptic(theta[p, q], sets[LAM_UP, p, q])
            mu_lo[p, q] = _elliptic(theta[p, q], sets[LAM_LO, p, q])
            z_up[p, q] = (A[p] - sets[B, p, q]) / sets[A_UP, p, q]
            z_lo[p, q] = (A[p] - sets[B, p, q]) / sets[A_LO, p, q]
            S_up += mu_up[p, q]
            S_lo += mu_lo[p, q]
    inv_up = 1.0 / S_up if S_up > 0.0 else 0.0  # a branch where no unit fires contributes nothing
    inv_lo = 1.0 / S_lo if S_lo > 0.0 else 0.0
    wg = np.zeros(n_q)  # sum_k w_qk g_k
    branch_up, branch_lo = np.zeros(n_k), np.zeros(n_k)
    mean_up, mean_lo = 0.0, 0.0
    for q in range(n_q):
        set_up, set_lo = 0.0, 0.0
        for p in range(n_p):
            set_up += mu_up[p, q] * _wavelet(z_up[p, q])[0]
            set_lo += mu_lo[p, q] * _wavelet(z_lo[p, q])[0]
        for k in range(n_k):
            w = weights[OMEGA, q, k] - weights[CHI, q, k]
            wg[q] += w * g_scale
            branch_up[k] += w * set_up
            branch_lo[k] += w * set_lo
        mean_up += set_up * wg[q]
        mean_lo += set_lo * wg[q]
    for k in range(n_k):
        u[k] = 0.5 * (branch_up[k] * inv_up + branch_lo[k] * inv_lo)
    mean_up, mean_lo = mean_up * inv_up, mean_lo * inv_lo
    unit = np.zeros(n_q)
    for p in range(n_p):
        for q in range(n_q):
            psi_up, dpsi_up = _wavelet(z_up[p, q])
            psi_lo, dpsi_lo = _wavelet(z_lo[p, q])
            d_mu_up = 0.5 * (psi_up * wg[q] - mean_up) * inv_up
            d_mu_lo = 0.5 * (psi_lo * wg[q] - mean_lo) * inv_lo
            dt_up, dl_up = _elliptic_derivatives(theta[p, q], sets[LAM_UP, p, q], mu_up[p, q])
            dt_lo, dl_lo = _elliptic_derivatives(theta[p, q], sets[LAM_LO, p, q], mu_lo[p, q])
            through_theta = d_mu_up * dt_up + d_mu_lo * dt_lo
            wavelet_up = 0.5 * mu_up[p, q] * wg[q] * dpsi_up * inv_up
            wavelet_lo = 0.5 * mu_lo[p, q] * wg[q] * dpsi_lo * inv_lo
            unit[q] += mu_up[p, q] * psi_up * inv_up + mu_lo[p, q] * psi_lo * inv_lo
            v, a_up, a_lo = sets[V, p, q], sets[A_UP, p, q], sets[A_LO, p, q]
            sets[M, p, q] -= rates[M] * (through_theta * (-1.0 / v))
            sets[V, p, q] = v - rates[V] * (through_theta * (-theta[p, q] / v))
            sets[LAM_UP, p, q] -= rates[LAM_UP] * (d_mu_up * dl_up)
            sets[LAM_LO, p, q] -= rates[LAM_LO] * (d_mu_lo * dl_lo)
            sets[B, p, q] -= rates[B] * (wavelet_up * (-1.0 / a_up) + wavelet_lo * (-1.0 / a_lo))
            sets[A_UP, p, q] = a_up - rates[A_UP] * (wavelet_up * (-z_up[p, q] / a_up))
            sets[A_LO, p, q] = a_lo - rates[A_LO] * (wavelet_lo * (-z_lo[p, q] / a_lo))
    for q in range(n_q):
        for k in range(n_k):
            gradient = 0.5 * unit[q] * g_scale
            weights[OMEGA, q, k] -= rates[7] * gradient
            weights[CHI, q, k] -= rates[8] * -gradient
    if clamp:
        for p in range(n_p):
            for q in range(n_q):
                lam_lo = _clip(sets[LAM_LO, p, q], 0.3, 5.0)
                sets[LAM_LO, p, q] = lam_lo
                sets[LAM_UP, p, q] = _clip(sets[LAM_UP, p, q], lam_lo, 10.0)
                sets[V, p, q] = _clip(sets[V, p, q], 0.05, 2.0)
                sets[A_UP, p, q] = max(sets[A_UP, p, q], 0.05) if sets[A_UP, p, q] == sets[A_UP, p, q] else np.nan
                sets[A_LO, p, q] = max(sets[A_LO, p, q], 0.05) if sets[A_LO, p, q] == sets[A_LO, p, q] else np.nan
                sets[M, p, q] = _clip(sets[M, p, q], -1.5, 1.5)
