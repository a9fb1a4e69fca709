"""Compiled steps of the joint-space controllers for one simulation: AFSMC, SMC, VSC, FBSA-VSC, computed-torque PD.

The compiled closed loop (docs/compiled_kernels.md, "Controller steps") calls a controller's law once per control
period as ``step(t, x, r, r_dot, r_ddot, u, signals, *args)``: ``x`` ``(n_states,)``,
the reference ``(n,)`` each, ``u`` ``(n,)`` and ``signals`` ``(n_signals,)`` written,
the adaptive state in ``args`` advanced in place, exactly like ``compute``.

The adaptive laws (AFSMC, VSC, FBSA-VSC) run their batch kernels of
:mod:`.arm_kernels` with a batch of one, so a compiled run gets the bits of the
controller's own compiled ``compute``. The models they invert are the nominal
plant's compiled kernels (``compiled_joint_space_model``, ``compiled_mass_matrix``,
...), closed over by a factory per plant; their arguments travel as one tuple
inside ``args``. SMC and the computed-torque PD have no batch kernel: their steps
here are the numpy ``compute`` written out in the same order.
"""

from __future__ import annotations

import functools

import numpy as np

from ..compiled import CompiledPart
from ..fuzzy.kernels import njit
from .arm_kernels import afsmc_step, fbsa_vsc_step, vsc_step
from .kernels import clipped

#: ``f_hat`` of :class:`~.arm_smc.ArmSMC`, as codes the step switches on.
F_HAT_CODES = {"printed": 0, "zero": 1, "nominal_model": 2, "half_model": 3}


def plant_part(plant, method: str) -> CompiledPart | None:
    """``plant.compiled_<method>()``, or ``None`` for a plant (a plugin's) that offers no such term."""
    offer = getattr(plant, f"compiled_{method}", None)
    return None if offer is None else offer()


def law_is_the_class_own(controller, base: type, methods=("compute",)) -> bool:
    """Whether ``controller`` runs ``base``'s own ``methods`` (no subclass or instance replaced one)."""
    return all(getattr(type(controller), m) is getattr(base, m) and m not in vars(controller) for m in methods)


@njit
def copy_inputs(x, Q, u):
    """``u = Q``: the inputs of a plant whose kernel already divided the generalized force by its gear."""
    for i in range(Q.shape[0]):
        u[i] = Q[i]


@njit
def afsmc(t, x, r, r_dot, r_ddot, u, signals, outputs, rates, c1, c2, phi, alpha1, alpha2, dt,
          kind, center, gain, low, high, sizes, integral, theta, E, mu):
    """Paper 002's AFSMC (:func:`.arm_kernels.afsmc_step` with a batch of one); constants carry that axis.

    ``integral``, ``E`` ``(n,)`` and ``theta`` ``(n, 2)`` are the controller's own arrays, advanced in place.
    """
    n = outputs.shape[0]
    afsmc_step(x.reshape((1, x.shape[0])), r, r_dot, r_ddot, outputs, rates, c1, c2, phi, alpha1, alpha2, dt,
               kind, center, gain, low, high, sizes, integral.reshape((1, n)), theta.reshape((1, n, 2)),
               E.reshape((1, n)), u.reshape((1, n)), signals.reshape((1, signals.shape[0])), mu)


@functools.cache
def model_based(law: str, model, to_inputs):
    """The step of VSC (``law="vsc"``) or FBSA-VSC (``"fbsa_vsc"``) over a plant's compiled
    ``model(x, M, h, *model_args)`` and ``to_inputs(x, Q, u, *inputs_args)``."""
    if law == "vsc":
        @njit
        def vsc(t, x, r, r_dot, r_ddot, u, signals, outputs, rates, slope, phi, K1, K2, K3, gear, dt,
                integral, mass, bias, torque, model_args, inputs_args):
            """Paper 004's VSC: the nominal model at ``x``, :func:`.arm_kernels.vsc_step`, the inputs."""
            n = outputs.shape[0]
            model(x, mass, bias, *model_args)
            vsc_step(x.reshape((1, x.shape[0])), r, r_dot, r_ddot, outputs, rates, slope, phi, K1, K2, K3, gear,
                     dt, mass.reshape((1, n, n)), bias.reshape((1, n)), integral.reshape((1, n)),
                     torque.reshape((1, n)), signals.reshape((1, signals.shape[0])))
            to_inputs(x, torque, u, *inputs_args)

        return vsc

    @njit
    def fbsa_vsc(t, x, r, r_dot, r_ddot, u, signals, outputs, rates, slope, phi, K1, k2, gamma, gear, dt,
                 kind, center, gain, low, high, sizes, table_z, table_y, theta, mu, mass, bias, torque,
                 model_args, inputs_args):
        """Paper 004's FBSA-VSC: the nominal model at ``x``, :func:`.arm_kernels.fbsa_vsc_step`, the inputs."""
        n = outputs.shape[0]
        model(x, mass, bias, *model_args)
        fbsa_vsc_step(x.reshape((1, x.shape[0])), r, r_dot, r_ddot, outputs, rates, slope, phi, K1, k2, gamma,
                      gear, dt, mass.reshape((1, n, n)), bias.reshape((1, n)), kind, center, gain, low, high, sizes,
                      table_z, table_y, theta.reshape((1, n, theta.shape[1])), mu, torque.reshape((1, n)),
                      signals.reshape((1, signals.shape[0])))
        to_inputs(x, torque, u, *inputs_args)

    return fbsa_vsc


def model_based_part(controller, law: str, head: tuple, tail: tuple, state: tuple) -> CompiledPart | None:
    """The :class:`CompiledPart` of a VSC/FBSA-VSC: ``head`` and ``tail`` its kernel's constants
    (batch axis of one), ``state`` its own arrays; ``None`` without the plant's compiled model."""
    plant, n = controller.plant, controller.n
    model = plant_part(plant, "joint_space_model")
    mapped = getattr(plant, "inputs_from_generalized", None) is not None
    to_inputs = plant_part(plant, "inputs_from_generalized") if mapped else CompiledPart(copy_inputs, ())
    if model is None or to_inputs is None:
        return None
    scratch = (np.zeros((n, n)), np.zeros(n), np.zeros(n))
    step = model_based(law, model.function, to_inputs.function)
    return CompiledPart(step, (*head, *tail, *state, *scratch, model.args, to_inputs.args))


@njit
def _no_model(*args):
    """Stands in for the plant's model kernels a step does not call (its call is never reached)."""


def nominal_model(plant, parts: tuple[str, ...]) -> tuple[bool, list[CompiledPart | None]]:
    """``(joint_space, parts)``: the plant's own ``joint_space_model`` where it has one (as ``compute`` takes it:
    a MuJoCo-wide plant may hold joints that are not its own, docs/models/planar_arm.md §4), else ``parts``.

    The parts not used are :func:`_no_model` stand-ins; a missing compiled term is ``None``.
    """
    stand_in = CompiledPart(_no_model, ())
    if getattr(plant, "joint_space_model", None) is not None:
        return True, [plant_part(plant, "joint_space_model")] + [stand_in] * len(parts)
    return False, [stand_in] + [plant_part(plant, method) for method in parts]


@functools.cache
def arm_smc(joint_space, joint_space_model, joint_state, bias_force):
    """The step of paper 002's classical SMC (:class:`~.arm_smc.ArmSMC`) over a plant's compiled
    ``joint_space_model(x, M, h, *args)`` (``joint_space``), or ``joint_state(x, qpos, qvel, *args)`` and
    ``bias_force(qpos, qvel, out, *args)``."""

    @njit
    def step(t, x, r, r_dot, r_ddot, u, signals, outputs, rates, c1, c2, phi, mass_estimate, K, dt, f_hat_code,
             integral, qpos, qvel, mass, f_hat, model_args, joint_state_args, bias_args):
        """``tau = f_hat + M_hat (r_ddot - c1 e_dot - c2 e) - K sat(s/Phi)``; ``integral`` advances in place."""
        n = outputs.shape[0]
        if f_hat_code == 0:  # printed: 0.5 x' + [2, 1], the joint rates read from x as compute reads them
            f_hat[0], f_hat[1] = 0.5 * x[rates[0]] + 2.0, 0.5 * x[rates[1]] + 1.0
        elif f_hat_code == 1:
            for i in range(n):
                f_hat[i] = 0.0 * x[rates[i]]
        else:
            if joint_space:
                joint_space_model(x, mass, f_hat, *model_args)
            else:
                joint_state(x, qpos, qvel, *joint_state_args)
                bias_force(qpos, qvel, f_hat, *bias_args)
            if f_hat_code == 3:
                for i in range(n):
                    f_hat[i] = 0.5 * f_hat[i]
        for i in range(n):
            e = x[outputs[i]] - r[i]
            e_dot = x[rates[i]] - r_dot[i]
            s = e_dot + c1[i] * e + c2[i] * integral[i]
            u[i] = f_hat[i] + mass_estimate * (r_ddot[i] - c1[i] * e_dot - c2[i] * e) - K[i] * clipped(s / phi[i])
            signals[i], signals[n + i], signals[2 * n + i] = s, e, e_dot
            integral[i] = integral[i] + dt * e

    return step


def arm_smc_part(controller) -> CompiledPart | None:
    """The :class:`CompiledPart` of an :class:`~.arm_smc.ArmSMC` after ``reset(())``, or ``None``."""
    plant, n, code = controller.plant, controller.n, F_HAT_CODES[controller.f_hat_kind]
    joint_space, parts = nominal_model(plant, ("joint_state", "bias_force"))
    if code < 2:  # the printed and the zero f_hat read x alone
        joint_space, parts = False, [CompiledPart(_no_model, ())] * 3
    if any(p is None for p in parts) or (code == 0 and n != 2):  # the printed f_hat has two entries
        return None
    qpos, qvel = (np.zeros(np.shape(a)) for a in plant.joint_state(np.zeros(plant.n_states)))
    constants = (controller._outputs.astype(np.int64), controller._rates.astype(np.int64),
                 *(np.ascontiguousarray(a, dtype=float) for a in (controller.c1, controller.c2, controller.phi)),
                 controller.mass_estimate, np.ascontiguousarray(controller.K, dtype=float), controller.dt, code)
    return CompiledPart(arm_smc(joint_space, *(p.function for p in parts)),
                        (*constants, controller.integral, qpos, qvel, np.zeros((n, n)), np.zeros(n),
                         *(p.args for p in parts)))


@functools.cache
def computed_torque_pd(joint_space, joint_space_model, joint_state, mass_matrix, bias_force):
    """The step of :class:`~.linear.ComputedTorquePD` over a plant's compiled ``joint_space_model``
    (``joint_space``), or its ``joint_state``, ``mass_matrix`` and ``bias_force``."""

    @njit
    def step(t, x, r, r_dot, r_ddot, u, signals, outputs, rates, kp, kd, qpos, qvel, mass, bias,
             acceleration, model_args, joint_state_args, mass_args, bias_args):
        """``u = tau = M(q) (r_ddot - K_d e_dot - K_p e) + bias(q, q')`` (a generalized force: the loop
        divides by the actuators' gear); ``signals = e``."""
        n = outputs.shape[0]
        if joint_space:
            joint_space_model(x, mass, bias, *model_args)
        else:
            joint_state(x, qpos, qvel, *joint_state_args)
            mass_matrix(qpos, mass, *mass_args)
            bias_force(qpos, qvel, bias, *bias_args)
        for i in range(n):
            e = x[outputs[i]] - r[i]
            acceleration[i] = r_ddot[i] - kd[i] * (x[rates[i]] - r_dot[i]) - kp[i] * e
            signals[i] = e
        for i in range(n):
            total = mass[i, 0] * acceleration[0]  # the order of fuzzy_sm._arrays.matvec
            for j in range(1, n):
                total += mass[i, j] * acceleration[j]
            u[i] = total + bias[i]

    return step


def computed_torque_pd_part(controller) -> CompiledPart | None:
    """The :class:`CompiledPart` of a :class:`~.linear.ComputedTorquePD`, or ``None``."""
    plant, n = controller.plant, len(controller._outputs)
    joint_space, parts = nominal_model(plant, ("joint_state", "mass_matrix", "bias_force"))
    if any(p is None for p in parts):
        return None
    qpos, qvel = (np.zeros(np.shape(a)) for a in plant.joint_state(np.zeros(plant.n_states)))
    constants = (controller._outputs.astype(np.int64), controller._rates.astype(np.int64),
                 np.ascontiguousarray(np.broadcast_to(controller.kp, (n,)), dtype=float),
                 np.ascontiguousarray(np.broadcast_to(controller.kd, (n,)), dtype=float))
    width = n if joint_space else len(qvel)  # the arm's own model, or MuJoCo-wide terms
    scratch = (qpos, qvel, np.zeros((width, width)), np.zeros(width), np.zeros(n))
    return CompiledPart(computed_torque_pd(joint_space, *(p.function for p in parts)),
                        (*constants, *scratch, *(p.args for p in parts)))
