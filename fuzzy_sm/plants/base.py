"""The common shape of an analytic plant.

An analytic plant is the papers' equations of motion for one MJCF model, with its
parameters read from the compiled :class:`mujoco.MjModel` (never a second copy of
the numbers), plus the mapping between MuJoCo's ``qpos/qvel`` and the paper's
state ordering. It knows nothing about controllers, and nothing about MuJoCo's
*simulation* (it never steps or reads an ``MjData``): tests compare it with
MuJoCo instead.

Everything is batch-first: states ``(..., n_states)``, generalized coordinates
``(..., nq)``, inputs ``(..., n_inputs)``. Parameters are floats, or arrays that
broadcast against the batch shape (one value per simulation in a sweep).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np


class ModelStructureError(ValueError):
    """The MJCF model does not have the structure the analytic plant realises."""


@dataclass(frozen=True)
class Parameter:
    """A named physical parameter a scenario may override on the compiled model.

    ``choices`` makes it a switch: only those values are accepted, and it cannot vary during a run
    (the families' ``passive``, docs/models/families.md §4).
    """

    description: str
    get: Callable[[mujoco.MjModel], float]
    set: Callable[[mujoco.MjModel, float], None]
    positive: bool = True
    choices: tuple[float, ...] | None = None

    def problem(self, value) -> str | None:
        """What is wrong with ``value`` for this parameter (one phrase), or ``None``."""
        if self.choices is not None and value not in self.choices:
            return f"expected one of {', '.join(f'{c:g}' for c in self.choices)}, got {value}"
        if self.positive and not value > 0:
            return f"expected a positive number, got {value}"
        return None


class Plant(ABC):
    """Analytic dynamics of one MJCF model in MuJoCo's generalized coordinates.

    Subclasses set the class attributes and implement the abstract methods.
    The equations of motion are ``M(q) qacc + bias(q, qvel) = B u + tau``.
    """

    #: The ``<mujoco model="...">`` name of the MJCF file the plant realises.
    model_name: ClassVar[str]
    #: The paper's state, in the paper's order (``x1 ... xn``).
    state_names: ClassVar[tuple[str, ...]]
    #: What each state is, for plots and tables.
    state_descriptions: ClassVar[tuple[str, ...]]
    #: Tracked outputs (subset of ``state_names``), the states that are their rates,
    #: and the names of their references.
    output_names: ClassVar[tuple[str, ...]]
    output_rates: ClassVar[tuple[str, ...]]
    reference_names: ClassVar[tuple[str, ...]]
    #: Control inputs, in ``ctrl`` order, and what they are.
    input_names: ClassVar[tuple[str, ...]]
    input_descriptions: ClassVar[tuple[str, ...]]
    #: Acceleration disturbance channels ``d1 ... dk`` of the paper: ``d_i`` adds to
    #: the acceleration of the paper's i-th second-order coordinate.
    disturbance_names: ClassVar[tuple[str, ...]]
    #: Named physical parameters a scenario may override.
    parameters: ClassVar[dict[str, Parameter]]
    #: Sampling ranges of ``fuzzy-sm validate``: ``qpos`` (low, high) per coordinate,
    #: and symmetric bounds for ``qvel``, ``ctrl`` and the disturbance ``d``.
    validation_ranges: ClassVar[dict]
    #: Worst error allowed between MuJoCo and the analytic model, per check of
    #: :func:`fuzzy_sm.plants.validation.cross_check` (``paper``, ``lagrange``,
    #: ``mass``, ``bias``, ``disturbance``, ``applyft``); missing checks use 1e-10.
    validation_tolerances: ClassVar[dict[str, float]] = {}

    @classmethod
    @abstractmethod
    def from_model(cls, model: mujoco.MjModel) -> "Plant":
        """Read the plant's parameters from a compiled model, checking its structure."""

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    @property
    def actuator_gear(self) -> np.ndarray:
        """The gear of each input's actuator, ``(n_inputs,)`` (ones unless the plant read them from its model).

        The input ``u`` is a generalized force; the closed loop writes ``ctrl = u / actuator_gear``
        and MuJoCo's motor applies ``gear * ctrl`` (docs/engine.md, :mod:`fuzzy_sm.plants.actuators`).
        """
        gear = self.__dict__.get("_actuator_gear")
        return np.ones(self.n_inputs) if gear is None else gear

    @actuator_gear.setter
    def actuator_gear(self, gear) -> None:
        self.__dict__["_actuator_gear"] = np.asarray(gear, dtype=float)

    # --- state mappings -------------------------------------------------------
    @abstractmethod
    def observe(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """The paper's state x from MuJoCo's ``qpos, qvel``."""

    @abstractmethod
    def joint_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's ``(qpos, qvel)`` from the paper's state x (inverse of ``observe``)."""

    # --- dynamics in MuJoCo's coordinates --------------------------------------
    @abstractmethod
    def mass_matrix(self, qpos: np.ndarray) -> np.ndarray:
        """M(q), shape ``(..., nv, nv)``: what ``mj_fullM`` returns."""

    @abstractmethod
    def bias_force(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Coriolis, centrifugal and gravity forces, ``(..., nv)``: MuJoCo's ``qfrc_bias``."""

    @abstractmethod
    def actuator_force(self, u: np.ndarray) -> np.ndarray:
        """Generalized force of the actuators for control ``u``, ``(..., nv)``."""

    @abstractmethod
    def disturbance_to_qacc(self, d: np.ndarray) -> np.ndarray:
        """The shift of MuJoCo's ``qacc`` that the paper's acceleration disturbance d causes.

        ``d`` has shape ``(..., len(disturbance_names))`` in the paper's order;
        the result ``(..., nv)`` is in MuJoCo's order (and coordinates).
        """

    def passive_force(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray | None:
        """Generalized force of the plant's own joint effects that MJCF cannot express
        (paper 002's configuration-dependent friction), ``(..., nv)``; ``None`` if none.

        The closed loop writes it into ``data.qfrc_applied`` every physics step: it is
        part of the plant, not a disturbance.
        """
        return None

    def paper_qacc(self, qpos: np.ndarray, qvel: np.ndarray, u: np.ndarray) -> np.ndarray | None:
        """The accelerations of the paper's printed equations (including any passive
        forces they print), in MuJoCo's coordinates; ``None`` if the paper prints
        nothing beyond the Lagrangian form."""
        return None

    def qacc(self, qpos, qvel, u, tau=None) -> np.ndarray:
        """Generalized accelerations from the Lagrangian form, ``(..., nv)``.

        Includes :meth:`passive_force`; ``tau`` is any further generalized force.
        """
        rhs = self.actuator_force(u) - self.bias_force(qpos, qvel)
        passive = self.passive_force(qpos, qvel)
        if passive is not None:
            rhs = rhs + passive
        if tau is not None:
            rhs = rhs + tau
        return np.linalg.solve(self.mass_matrix(qpos), rhs[..., None])[..., 0]

    def state_derivative(self, x, u, tau=None) -> np.ndarray:
        """``dx/dt`` of the paper's state from the Lagrangian form.

        ``observe`` is linear in ``(qpos, qvel)`` for every plant here, so mapping
        ``(qvel, qacc)`` through it gives the derivative of x.
        """
        qpos, qvel = self.joint_state(x)
        return self.observe(qvel, self.qacc(qpos, qvel, u, tau))

    def linearize(self, x0=None, u0=None, step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of ``dx/dt ~ A (x - x0) + B (u - u0)`` by central differences (default: the origin)."""
        x0 = np.zeros(self.n_states) if x0 is None else np.asarray(x0, dtype=float)
        u0 = np.zeros(self.n_inputs) if u0 is None else np.asarray(u0, dtype=float)
        eye_x, eye_u = np.eye(self.n_states) * step, np.eye(self.n_inputs) * step
        A = np.stack([(self.state_derivative(x0 + h, u0) - self.state_derivative(x0 - h, u0)) / (2 * step)
                      for h in eye_x], axis=-1)
        B = np.stack([(self.state_derivative(x0, u0 + h) - self.state_derivative(x0, u0 - h)) / (2 * step)
                      for h in eye_u], axis=-1)
        return A, B

    # --- compiled forms (docs/compiled_kernels.md, "Plant kernels") -----------------
    # Each returns a CompiledPart (a numba function and its trailing arguments, one
    # simulation) or None: no compiled form, the engine takes the Python path.
    def compiled_observe(self):
        """``observe(qpos (nq,), qvel (nv,), x (n_states,) OUT, *args)``, or ``None``."""
        return None

    def compiled_joint_state(self):
        """``joint_state(x (n_states,), qpos (nq,) OUT, qvel (nv,) OUT, *args)``, or ``None``."""
        return None

    def compiled_mass_matrix(self):
        """``mass_matrix(qpos (nq,), M (nv, nv) OUT, *args)``, or ``None``."""
        return None

    def compiled_bias_force(self):
        """``bias_force(qpos (nq,), qvel (nv,), bias (nv,) OUT, *args)``, or ``None``."""
        return None

    def compiled_actuator_force(self):
        """``actuator_force(u (n_inputs,), tau (nv,) OUT, *args)``, or ``None``."""
        return None

    def compiled_disturbance_to_qacc(self):
        """``to_qacc(d (n_d,), qacc (nv,) OUT, *args)``, or ``None``."""
        return None

    def compiled_passive(self):
        """``passive(qpos (nq,), qvel (nv,), qfrc (nv,) OUT, *args)`` (overwrites), or ``None``.

        ``None`` also when :meth:`passive_force` is ``None`` (the plant applies no passive force).
        """
        return None

    def refresh(self, model: mujoco.MjModel) -> None:
        """Re-read the parameters after the model changed during a run (time-varying masses)."""
        self.__dict__.update(type(self).from_model(model).__dict__)


def model_name(model: mujoco.MjModel) -> str:
    """The ``<mujoco model="...">`` attribute of a compiled model."""
    return model.names.split(b"\0", 1)[0].decode()


def require(condition: bool, message: str) -> None:
    if not condition:
        raise ModelStructureError(message)


def axis_inertia(model: mujoco.MjModel, body: int, axis_in_body: np.ndarray) -> float:
    """Rotational inertia of a body about its centre of mass, around an axis given in the body frame."""
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, model.body_iquat[body])
    rotation = rotation.reshape(3, 3)  # inertial frame -> body frame
    a = rotation.T @ axis_in_body
    return float(a @ (model.body_inertia[body] * a))
