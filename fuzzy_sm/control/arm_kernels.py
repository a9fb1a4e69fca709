"""Compiled per-step laws of the arm controllers: paper 002's AFSMC, paper 004's VSC and FBSA-VSC.

Like :mod:`.kernels`: one call per control step for a batch of ``B`` simulations,
visited one after another, arrays and scalars only; the classes' numpy code in
:mod:`.arm_smc` and :mod:`.vsc` is the reference (docs/performance.md). The
model-based laws take the nominal model's ``M(q)`` and ``C q' + G`` as inputs: the
analytic plant computes them (batch-first numpy), so that the law never holds a copy
of the plant's equations.

Per joint ``i`` of ``n``: ``e_i = x[outputs[i]] - r_i``, ``e_dot_i = x[rates[i]] - r_dot_i``.
"""

from __future__ import annotations

import math

import numpy as np

from ..fuzzy.kernels import njit, normalised_memberships
from .kernels import clipped


@njit
def afsmc_step(x, r, r_dot, r_ddot, outputs, rates, c1, c2, phi, alpha1, alpha2, dt,
               kind, center, gain, low, high, sizes, integral, theta, E, tau, signals, mu):
    """Paper 002's adaptive fuzzy SMC (:class:`~.arm_smc.AFSMC`), one step for a batch.

    Shapes: ``x`` ``(B, n_states)``; ``r, r_dot`` and the gains ``(n,)``; ``integral``,
    ``E`` ``(B, n)`` and ``theta`` ``(B, n, 2)`` advance in place; ``tau`` ``(B, n)`` and
    ``signals`` ``(B, 7 n)`` (``s, e, e_dot, theta, E``) are written; ``mu`` ``(1, 2)`` is scratch.
    The gains, ``dt``, ``center, gain, low, high`` carry the batch axis (one row per simulation).
    """
    n = outputs.shape[0]
    z = np.empty(1)
    for b in range(x.shape[0]):
        for i in range(n):
            e = x[b, outputs[i]] - r[i]
            e_dot = x[b, rates[i]] - r_dot[i]
            s = e_dot + c1[b, i] * e + c2[b, i] * integral[b, i]
            z[0] = s
            normalised_memberships(z, kind, center[b], gain[b], low[b], high[b], sizes, mu)
            tau[b, i] = theta[b, i, 0] * mu[0, 0] + theta[b, i, 1] * mu[0, 1] + E[b, i] * clipped(s / phi[b, i])
            signals[b, i], signals[b, n + i], signals[b, 2 * n + i] = s, e, e_dot
            signals[b, 3 * n + 2 * i], signals[b, 3 * n + 2 * i + 1] = theta[b, i, 0], theta[b, i, 1]
            signals[b, 5 * n + i] = E[b, i]
            step = dt[b] * (alpha1[b, i] * s)
            theta[b, i, 0] = theta[b, i, 0] - step * mu[0, 0]
            theta[b, i, 1] = theta[b, i, 1] - step * mu[0, 1]
            E[b, i] = E[b, i] - dt[b] * alpha2[b, i] * abs(s)
            integral[b, i] = integral[b, i] + dt[b] * e


@njit
def _model_torque(mass, demand, bias, i):
    """``(M demand)_i + h_i``, the sum in the order of :func:`fuzzy_sm._arrays.matvec`."""
    total = 0.0
    for j in range(demand.shape[0]):
        total += mass[i, j] * demand[j]
    return total + bias[i]


@njit
def vsc_step(x, r, r_dot, r_ddot, outputs, rates, slope, phi, K1, K2, K3, gear, dt, mass, bias,
             integral, torque, signals):
    """Paper 004's classical VSC (:class:`~.vsc.VSC`), one step for a batch.

    ``mass`` ``(B, n, n)`` and ``bias`` ``(B, n)`` are the nominal model at ``x``;
    ``integral`` ``(B, n)`` advances in place; ``torque`` ``(B, n)`` and ``signals``
    ``(B, 3 n)`` (``S, e, int S``) are written. The gains, ``gear`` and ``dt`` carry the batch axis.
    """
    n = outputs.shape[0]
    demand = np.empty(n)
    surface = np.empty(n)
    for b in range(x.shape[0]):
        for i in range(n):
            e = x[b, outputs[i]] - r[i]
            e_dot = x[b, rates[i]] - r_dot[i]
            surface[i] = e_dot + slope[b, i] * e
            demand[i] = r_ddot[i] - slope[b, i] * e_dot
            signals[b, n + i] = e
        for i in range(n):
            S = surface[i]
            Q = (_model_torque(mass[b], demand, bias[b], i) - K1[b, i] * clipped(S / phi[b, i]) - K2[b, i] * S
                 - K3[b, i] * integral[b, i])
            torque[b, i] = Q / gear[b, i]
            signals[b, i], signals[b, 2 * n + i] = S, integral[b, i]
            integral[b, i] = integral[b, i] + dt[b] * S


@njit
def interpolate(z, table_z, table_y):
    """``np.interp(z, table_z, table_y)``: linear inside the table, its end values outside."""
    if z != z:
        return z
    last = table_z.shape[0] - 1
    if z <= table_z[0]:
        return table_y[0]
    if z >= table_z[last]:
        return table_y[last]
    j = np.searchsorted(table_z, z, side="right") - 1
    slope = (table_y[j + 1] - table_y[j]) / (table_z[j + 1] - table_z[j])
    return slope * (z - table_z[j]) + table_y[j]


@njit
def fbsa_vsc_step(x, r, r_dot, r_ddot, outputs, rates, slope, phi, K1, k2, gamma, gear, dt, mass, bias,
                  kind, center, gain, low, high, sizes, table_z, table_y, theta, mu, torque, signals):
    """Paper 004's fuzzy backstepping adaptive VSC (:class:`~.vsc.FBSAVSC`), one step for a batch.

    ``theta`` ``(B, n, n_sets)`` advances in place; ``torque`` ``(B, n)`` and ``signals``
    ``(B, 5 n)`` (``S, e, alpha, tau_fz, ||theta||``) are written; ``mu`` ``(1, n_sets)``
    is scratch; ``table_z, table_y`` tabulate the Mamdani saturation. The gains, ``gear``, ``dt``
    and ``center, gain, low, high`` carry the batch axis.
    """
    n, n_sets = outputs.shape[0], theta.shape[2]
    demand = np.empty(n)
    sigma = np.empty(1)
    for b in range(x.shape[0]):
        for i in range(n):
            e = x[b, outputs[i]] - r[i]
            e_dot = x[b, rates[i]] - r_dot[i]
            S = e_dot + slope[b, i] * e
            demand[i] = r_ddot[i] - slope[b, i] * e_dot - k2[b, i] * S - e
            signals[b, i], signals[b, n + i] = S, e
        for i in range(n):
            S = signals[b, i]
            sigma[0] = S / phi[b, i]
            normalised_memberships(sigma, kind, center[b], gain[b], low[b], high[b], sizes, mu)
            tau_fz, squares = 0.0, 0.0
            for k in range(n_sets):
                tau_fz += theta[b, i, k] * mu[0, k]
                squares += theta[b, i, k] * theta[b, i, k]
            alpha = interpolate(sigma[0], table_z, table_y)
            Q = _model_torque(mass[b], demand, bias[b], i) + tau_fz - K1[b, i] * alpha
            torque[b, i] = Q / gear[b, i]
            signals[b, 2 * n + i], signals[b, 3 * n + i], signals[b, 4 * n + i] = alpha, tau_fz, math.sqrt(squares)
            step = dt[b] * (gamma[b, i] * S)
            for k in range(n_sets):
                theta[b, i, k] = theta[b, i, k] - step * mu[0, k]
