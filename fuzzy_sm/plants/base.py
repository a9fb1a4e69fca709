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
    """A named physical parameter a scenario may override on the compiled model."""

    description: str
    get: Callable[[mujoco.MjModel], float]
    set: Callable[[mujoco.MjModel, float], None]
    positive: bool = True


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
    #: Tracked outputs (subset of ``state_names``) and the names of their references.
    output_names: ClassVar[tuple[str, ...]]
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
    #: Worst absolute error allowed between MuJoCo and the analytic model.
    validation_tolerance: ClassVar[float] = 1e-10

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

    def qacc(self, qpos, qvel, u, tau=None) -> np.ndarray:
        """Generalized accelerations from the Lagrangian form, ``(..., nv)``."""
        rhs = self.actuator_force(u) - self.bias_force(qpos, qvel)
        if tau is not None:
            rhs = rhs + tau
        return np.linalg.solve(self.mass_matrix(qpos), rhs[..., None])[..., 0]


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
