"""What a kind's builder gets beside its validated config: the model, the plant, the time step,
the seed of its random numbers, the noise levels measured before the build, and the file for messages."""

from __future__ import annotations

import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import NoReturn

import mujoco
import numpy as np

from ..plants import Plant
from ..registry import SIGNALS
from ..sim.expressions import Expression, ExpressionError
from ..sim.signals import ExpressionSignal, Signal
from .errors import ScenarioError


@dataclass
class BuildContext:
    """The build of one scenario, as the builders of disturbances, references and signals see it.

    A builder reports a problem with :meth:`fail` (one line ``FILE: FIELD: message``);
    ``where`` is the field of the thing it builds (``disturbances[0]``, ``reference.x1``).
    """

    file: Path
    model: mujoco.MjModel
    plant: Plant
    timestep: float
    seed: int
    #: ``rms_of`` levels measured before the build, by the field of the ``rms_of`` (:mod:`.noise_levels`).
    levels: Mapping[str, float] = field(default_factory=dict)
    #: The fields of the signals that draw random numbers (the run then depends on the seed).
    random: list[str] = field(default_factory=list)

    def fail(self, where: str, message: str) -> NoReturn:
        raise ScenarioError(self.file, where, message)

    def seed_for(self, where: str) -> np.random.SeedSequence:
        """The random numbers of the thing at ``where``: keyed by its place in the file, so adding one
        does not change the others'."""
        return np.random.SeedSequence(self.seed, spawn_key=(zlib.crc32(where.encode()),))

    def level(self, where: str) -> float:
        """The noise level measured for the ``rms_of`` at ``where``."""
        return self.levels[where]

    @property
    def variables(self) -> tuple[str, ...]:
        """The names a signal's expression may use: ``t`` and the state."""
        return ("t",) + self.plant.state_names

    def body(self, name: str, where: str) -> int:
        """The id of the model's body ``name`` (not the world), or a one-line error at ``where``."""
        body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body <= 0:
            names = [self.model.body(b).name for b in range(1, self.model.nbody)]
            self.fail(where, f"no body {name!r} in the model; expected one of: {', '.join(names)}")
        return body

    def signal(self, spec, where: str) -> Signal:
        """A signal from its config: an expression string, or a registered kind (:data:`~fuzzy_sm.registry.SIGNALS`)."""
        seed = self.seed_for(where)
        try:
            if isinstance(spec, str):
                return ExpressionSignal(Expression(spec, self.variables))
            entry = SIGNALS.entry(spec.type)
            if entry.details.get("random", True):
                self.random.append(where)
            built = entry.details["build"](spec, seed, self, where)
            built.prepare(self.timestep)
            return built
        except ScenarioError:
            raise  # from a builder: already one line with its own field
        except (ExpressionError, ValueError) as err:
            self.fail(where, str(err))
