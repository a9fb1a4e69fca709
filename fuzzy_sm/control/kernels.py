"""Compiled per-step laws of the controllers, over the batch axis (docs/performance.md).

Each ``*_step`` kernel is the whole per-step law of one controller family — surfaces,
memberships, basis, estimates, the control law, its signals and the adaptive update with
projection — for a batch of ``B`` simulations, visited one after another (so a batch
member gets the bits it gets alone). The controller classes call them behind the
unchanged :class:`~fuzzy_sm.control.base.Controller` interface; their numpy code is the
reference the kernels are tested against (``backend="numpy"``).

Arguments are arrays and scalars only: a compiled closed loop can call these kernels
directly. The hierarchical law's constants travel in one float array, indexed by the
names below (:func:`hierarchical_constants` builds it from a controller).
"""

from __future__ import annotations

import math

import numpy as np

from ..fuzzy.kernels import advance_and_estimate, basis_slot, kronecker, njit, normalised_memberships

# Layout of the hierarchical law's constants (``law``).
(A1, K, EPS, REACHING, D_MIN, DT, GAMMA_W, W_BOUND, W_LEAK, TERMINAL,
 C1, C2, VALUE_P, FACTOR_P, EQUIVALENT_P, DEN, GAMMA, C1_OVER_GAMMA, C2_OVER_GAMMA) = range(19)
N_LAW = 19
#: Signals of the hierarchical fuzzy law, in the order of ``HierarchicalFuzzySMC.signal_names``.
N_HIERARCHICAL_SIGNALS = 18


def hierarchical_constants(controller) -> np.ndarray:
    """The ``law`` array of a :class:`~fuzzy_sm.control.hierarchical.HierarchicalFuzzySMC`."""
    law = np.zeros(N_LAW)
    law[[A1, K, EPS, REACHING, D_MIN, DT]] = (controller.a1, controller.k, controller.eps,
                                              controller.reaching_gain, controller.d_min, controller.dt)
    law[[GAMMA_W, W_BOUND, W_LEAK]] = controller.gamma_w, controller.w_bound, controller.w_leak
    law[C1], law[C2] = controller.surface1.c, controller.surface2.c
    if controller.terminal:
        p, q = controller.surface1.p, controller.surface1.q
        law[TERMINAL], law[VALUE_P], law[FACTOR_P], law[EQUIVALENT_P], law[DEN] = 1.0, p, p - q, 2 * q - p, q
        law[GAMMA] = controller.surface1.gamma
        # The reference evaluates c / gamma first, then multiplies: the same rounding here.
        law[C1_OVER_GAMMA] = controller.surface1.c / controller.surface1.gamma
        law[C2_OVER_GAMMA] = controller.surface2.c / controller.surface2.gamma
    return law


@njit
def real_power(z, numerator, denominator):
    """``z^(numerator/denominator)`` for an odd denominator (:func:`fuzzy_sm.control.surfaces.real_power`)."""
    magnitude = abs(z) ** (numerator / denominator)
    if numerator % 2 == 0:
        return magnitude
    if z > 0.0:
        return magnitude
    if z < 0.0:
        return -magnitude
    return z * magnitude  # 0 (times 0) or NaN, as np.sign(z) * magnitude


@njit
def clipped(z):
    """``sat(z) = min(max(z, -1), 1)``, NaN-propagating like numpy's."""
    if z != z:
        return z
    return min(max(z, -1.0), 1.0)


@njit
def _surface(law, e, e_dot, c, c_over_gamma):
    """``(s, phi, q)`` of a subsystem surface: its value, ``ds/de_dot`` and equivalent term (:mod:`.surfaces`)."""
    if law[TERMINAL] == 0.0:
        return e_dot + c * e, 1.0, c * e_dot
    den = law[DEN]
    value = real_power(e_dot, law[VALUE_P], den) + c * e
    factor = law[GAMMA] * real_power(e_dot, law[FACTOR_P], den)
    return value, factor, c_over_gamma * real_power(e_dot, law[EQUIVALENT_P], den)


@njit
def _hierarchical_law(x, r, r_dot, r_ddot, index, law, est, w_hat, signal):
    """The layered law of one simulation (spec of :mod:`.hierarchical`): ``(u, S, phi1, phi2)``.

    ``index`` holds the state positions ``(p1, v1, p2, v2)``; ``est`` the six estimates
    ``(f1, f2, b1, b2, rho1, rho2)``; the first six signals go to ``signal``.
    """
    a1, eps, reaching = law[A1], law[EPS], law[REACHING]
    e1_dot, e2_dot = x[index[1]] - r_dot[0], x[index[3]] - r_dot[1]
    s1, phi1, eq1 = _surface(law, x[index[0]] - r[0], e1_dot, law[C1], law[C1_OVER_GAMMA])
    s2, phi2, eq2 = _surface(law, x[index[2]] - r[1], e2_dot, law[C2], law[C2_OVER_GAMMA])
    S = a1 * s1 + s2
    f1, f2, b1, b2, rho1, rho2 = est[0], est[1], est[2], est[3], est[4], est[5]
    eta = w_hat + abs(a1) * rho1 + rho2
    q1 = eq1 + f1 - r_ddot[0]
    q2 = eq2 + f2 - r_ddot[1]
    if reaching != 0.0:
        q1 = q1 + reaching * clipped(s1 / eps)
        q2 = q2 + reaching * clipped(s2 / eps)
    u_eq1, u_eq2 = -q1 / b1, -q2 / b2
    D = a1 * b1 + b2
    if a1 < 0.0:
        guarded = D if (D != D or D < -law[D_MIN]) else -law[D_MIN]
    else:
        guarded = D if (D != D or D > law[D_MIN]) else law[D_MIN]
    u = u_eq1 + u_eq2 - (a1 * b1 * u_eq2 + b2 * u_eq1 + law[K] * S + eta * clipped(S / eps)) / guarded
    signal[0], signal[1], signal[2], signal[3], signal[4], signal[5] = s1, s2, S, D, eta, w_hat
    return u, S, phi1, phi2


@njit
def _fuzzy_law(x, r, r_dot, r_ddot, index, law, kind, center, gain, low, high, sizes, row_weights, radius, floor,
               theta, w_hat, norms, pending, bases, signal, mu, work):
    """:func:`hierarchical_fuzzy_step` of one simulation, on its own rows: returns ``(u, w_hat after the step)``."""
    est, factors = work[0], work[1]
    normalised_memberships(x, kind, center, gain, low, high, sizes, mu)
    slot = basis_slot(pending)  # the buffer the pending step does not read: no copy of xi
    kronecker(mu, sizes, bases[slot])
    advance_and_estimate(theta, pending, bases, slot, radius, floor, norms, est)
    u, S, phi1, phi2 = _hierarchical_law(x, r, r_dot, r_ddot, index, law, est, w_hat, signal)
    for j in range(6):  # recorded at time t, before the adaptive step
        signal[6 + j] = est[j]
        signal[12 + j] = norms[j]
    abs_S = abs(S)
    dt = law[DT]
    if law[TERMINAL] != 0.0:  # the estimation errors enter S_dot weighted by phi_r
        g1, g2 = S * phi1, S * phi2
        factors[0], factors[1], factors[2], factors[3] = g1, g2, g1 * u, g2 * u
        factors[4], factors[5] = abs_S * phi1, abs_S * phi2
    else:
        Su = S * u
        factors[0], factors[1], factors[2], factors[3], factors[4], factors[5] = S, S, Su, Su, abs_S, abs_S
    for j in range(6):  # theta_j += steps_j xi(x), held back (advance_and_estimate)
        pending[1 + j] = dt * (row_weights[j] * factors[j])
    pending[0] = 1.0 + slot
    leak = law[W_LEAK] if abs(w_hat) >= law[W_BOUND] else 0.0
    return u, w_hat + dt * (law[GAMMA_W] - leak * w_hat) * abs_S


@njit
def hierarchical_fuzzy_step(x, r, r_dot, r_ddot, index, law, kind, center, gain, low, high, sizes,
                            row_weights, radius, floor, theta, w_hat, norms, pending, bases, u, signals, mu, work):
    """One control step of HFSMC/AFHSMC/AFHTSMC for a batch (:class:`~.hierarchical.HierarchicalFuzzySMC`).

    Shapes: ``x`` ``(B, n_states)``; ``r, r_dot, r_ddot`` ``(2,)``; ``theta``
    ``(B, 6, n_rules)``, ``w_hat`` ``(B,)``, ``norms`` ``(B, 6)``, ``pending`` ``(B, 7)`` and
    ``bases`` ``(B, 2, n_rules)`` are advanced in place: the adaptive step of this call is held
    back and applied in the next call's pass over ``theta``
    (:func:`fuzzy_sm.fuzzy.kernels.advance_and_estimate`; :func:`fuzzy_sm.fuzzy.kernels.settle`
    applies it at once). ``u`` ``(B,)`` and ``signals`` ``(B, 18)`` are written; ``mu``
    ``(n_inputs, max_sets)`` and ``work`` ``(2, 6)`` are scratch. The basis tables come from
    :func:`fuzzy_sm.fuzzy.kernels.basis_tables`. The numbers a sweep may vary carry the batch
    axis (:func:`fuzzy_sm.fuzzy.kernels.per_simulation`): ``law`` ``(B, N_LAW)``,
    ``center, gain`` ``(B, n_inputs, max_sets)``, ``low, high`` ``(B, n_inputs)``,
    ``row_weights, radius, floor`` ``(B, 6)``; ``index``, ``kind`` and ``sizes`` are shared.
    """
    for b in range(x.shape[0]):
        u[b], w_hat[b] = _fuzzy_law(x[b], r, r_dot, r_ddot, index, law[b], kind, center[b], gain[b], low[b], high[b],
                                    sizes, row_weights[b], radius[b], floor[b], theta[b], w_hat[b], norms[b],
                                    pending[b], bases[b], signals[b], mu, work)


@njit
def hierarchical_fuzzy_run_step(t, x, r, r_dot, r_ddot, u, signals, index, law, kind, center, gain, low, high,
                                sizes, row_weights, radius, floor, theta, w_hat, norms, pending, bases, mu, work):
    """:func:`hierarchical_fuzzy_step` for one simulation, in the compiled loop's convention (docs/engine.md).

    ``x`` ``(n_states,)``, ``u`` ``(1,)`` and ``signals`` ``(18,)`` of one run; the constants and
    the state (``theta`` ``(1, 6, n_rules)``, ``w_hat`` ``(1,)``, ``norms`` ``(1, 6)``, ``pending``
    ``(1, 7)``, ``bases`` ``(1, 2, n_rules)``) carry a batch axis of one, as
    :meth:`HierarchicalFuzzySMC.compiled_step` hands them over; the law runs on their first rows.
    """
    u[0], w_hat[0] = _fuzzy_law(x, r, r_dot, r_ddot, index, law[0], kind, center[0], gain[0], low[0], high[0],
                                sizes, row_weights[0], radius[0], floor[0], theta[0], w_hat[0], norms[0], pending[0],
                                bases[0], signals, mu, work)


@njit
def lqr_step(t, x, r, r_dot, r_ddot, u, signals, gain, outputs, rates, error):
    """``u = -K (x - x_ref)`` of :class:`~fuzzy_sm.control.linear.LQR` for one simulation.

    ``gain`` ``(n_inputs, n_states)``; ``x_ref`` holds ``r`` at ``outputs`` and ``r_dot`` at
    ``rates`` (zero elsewhere); ``error`` ``(n_states,)`` is scratch. The sum runs in the
    order of :func:`fuzzy_sm._arrays.matvec` (left to right along a row).
    """
    error[:] = x
    for i in range(outputs.shape[0]):
        error[outputs[i]] -= r[i]
    for i in range(rates.shape[0]):
        error[rates[i]] -= r_dot[i]
    for i in range(gain.shape[0]):
        total = gain[i, 0] * error[0]
        for j in range(1, gain.shape[1]):
            total += gain[i, j] * error[j]
        u[i] = -total
