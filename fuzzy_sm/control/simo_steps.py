"""Compiled steps of the under-actuated (SIMO) controllers for one simulation: DSMC, TET2FNN, HSMC.

The compiled closed loop's convention (docs/compiled_kernels.md, "Controller steps"):
``step(t, x, r, r_dot, r_ddot, u, signals, *args)`` for one simulation, the adaptive
state in ``args`` advanced in place exactly like ``compute``.

Paper 003's decoupled SMC and TET2FNN run their batch kernels of
:mod:`.decoupled_kernels` with a batch of one (the bits of their compiled ``compute``).
The model-based laws (DSMC, HSMC) take the nominal plant's compiled ``control_affine``
(``f, b`` of ``x2' = f1 + b1 u``, ...), closed over by a factory per plant, its
arguments one tuple inside ``args``. The hierarchical SMC with the true model runs the
layered law of :mod:`.kernels` with its switching gain as the fixed ``eta``
(docs/controllers/hierarchical_smc.md, "The model-based baseline").
"""

from __future__ import annotations

import functools

import numpy as np

from ..compiled import CompiledPart
from ..fuzzy.kernels import njit, resolve_backend
from . import kernels as hierarchical_kernels
from .decoupled_kernels import decoupled_smc_step, tet2fnn_control_step
from .joint_steps import law_is_the_class_own, plant_part


@functools.cache
def decoupled_smc(control_affine):
    """The step of paper 003's decoupled SMC over a plant's compiled ``control_affine(x, f, b, *args)``."""

    @njit
    def step(t, x, r, r_dot, r_ddot, u, signals, surface, K, phi, floor, f, b, affine_args):
        """The model's ``f, b`` at ``x``, then :func:`.decoupled_kernels.decoupled_smc_step` (regulation: no ``r``)."""
        control_affine(x, f, b, *affine_args)
        decoupled_smc_step(x.reshape((1, x.shape[0])), surface, K, phi, floor, f.reshape((1, f.shape[0])),
                           b.reshape((1, b.shape[0])), u, signals.reshape((1, signals.shape[0])))

    return step


def decoupled_smc_part(controller, floor: float) -> CompiledPart | None:
    """The :class:`CompiledPart` of a :class:`~.decoupled.DecoupledSMC` after ``reset(())``, or ``None``."""
    affine = plant_part(controller.plant, "control_affine")
    if affine is None:
        return None
    return CompiledPart(decoupled_smc(affine.function),
                        (*controller._kernel_args, floor, np.zeros(3), np.zeros(3), affine.args))


@njit
def tet2fnn(t, x, r, r_dot, r_ddot, u, signals, surface, use_nn, scales, rates, sign, clamp, dt, zeta, eps,
            sets, weights, xi):
    """Paper 003's TET2FNN + compensator (:func:`.decoupled_kernels.tet2fnn_control_step`, a batch of one).

    ``sets`` ``(7, 3, n_q)``, ``weights`` ``(2, n_q, 1)`` and ``xi`` ``(1,)`` are the controller's own
    arrays, advanced in place; the constants carry the batch axis of one.
    """
    tet2fnn_control_step(x.reshape((1, x.shape[0])), surface, use_nn, scales, rates, sign, clamp, dt, zeta, eps,
                         sets.reshape((1,) + sets.shape), weights.reshape((1,) + weights.shape), xi, u,
                         signals.reshape((1, signals.shape[0])))


def tet2fnn_part(controller) -> CompiledPart | None:
    """The :class:`CompiledPart` of a :class:`~.decoupled.TET2FNNControl` after ``reset(())``.

    ``Xi`` becomes a 0-d view of the one-element array the step advances, so that the
    controller holds the compiled run's value after it.
    """
    xi = np.array(controller.xi, dtype=float).reshape(1)
    controller.xi = xi.reshape(())
    return CompiledPart(tet2fnn, (*controller._kernel_args, controller._sets, controller._weights, xi))


@functools.cache
def hierarchical_smc(control_affine):
    """The step of the model-based hierarchical SMC over a plant's compiled ``control_affine``."""
    law_of = hierarchical_kernels._hierarchical_law

    @njit
    def step(t, x, r, r_dot, r_ddot, u, signals, index, law, switching_gain, estimates, common, f, b, affine_args):
        """The true ``f, b`` at ``x`` as the estimates (``rho = 0``, ``eta`` the switching gain), then the law."""
        control_affine(x, f, b, *affine_args)
        estimates[0], estimates[1], estimates[2], estimates[3] = f[0], f[1], b[0], b[1]
        u[0] = law_of(x, r, r_dot, r_ddot, index, law, estimates, switching_gain, common)[0]
        for k in range(signals.shape[0]):  # s1, s2, S, D, eta
            signals[k] = common[k]

    return step


def hierarchical_constants(controller) -> np.ndarray:
    """The ``law`` array of :mod:`.kernels` for a :class:`~.hierarchical.HierarchicalSMC` (no adaptation)."""
    k = hierarchical_kernels
    law = np.zeros(k.N_LAW)
    law[[k.A1, k.K, k.EPS, k.REACHING, k.D_MIN, k.DT]] = (controller.a1, controller.k, controller.eps,
                                                          controller.reaching_gain, controller.d_min, controller.dt)
    law[k.C1], law[k.C2] = controller.surface1.c, controller.surface2.c
    if controller.terminal:
        p, q = controller.surface1.p, controller.surface1.q
        law[k.TERMINAL], law[k.VALUE_P], law[k.FACTOR_P], law[k.EQUIVALENT_P], law[k.DEN] = 1.0, p, p - q, 2 * q - p, q
        law[k.GAMMA] = controller.surface1.gamma
        law[k.C1_OVER_GAMMA] = controller.surface1.c / controller.surface1.gamma
        law[k.C2_OVER_GAMMA] = controller.surface2.c / controller.surface2.gamma
    return law


#: The hooks of HierarchicalSMC whose own code the compiled step encodes.
HSMC_HOOKS = ("compute", "estimates", "adapt", "extra_signals", "_saturate")


def hierarchical_smc_part(controller) -> CompiledPart | None:
    """The :class:`CompiledPart` of a :class:`~.hierarchical.HierarchicalSMC` itself, or ``None``.

    ``None`` on the numpy backend, for a subclass (the adaptive fuzzy controllers override
    its hooks and have their own step), for replaced surface methods, or a plant without
    a compiled ``control_affine``.
    """
    from .hierarchical import HierarchicalSMC  # the class whose law this is (same layer)
    from .surfaces import LinearSurface, TerminalSurface

    if resolve_backend() != "numba" or not law_is_the_class_own(controller, HierarchicalSMC, HSMC_HOOKS):
        return None
    for surface in (controller.surface1, controller.surface2):
        if type(surface) not in (LinearSurface, TerminalSurface) or vars(surface).keys() & {
                "value", "factor", "equivalent_term"}:
            return None
    affine = plant_part(controller.plant, "control_affine")
    if affine is None:
        return None
    index = np.array([controller._p1, controller._v1, controller._p2, controller._v2], dtype=np.int64)
    return CompiledPart(hierarchical_smc(affine.function), (
        index, hierarchical_constants(controller), float(controller.switching_gain), np.zeros(6), np.zeros(6),
        np.zeros(2), np.zeros(2), affine.args))
