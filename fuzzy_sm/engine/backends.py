"""Where the closed loop's physics runs: one ``MjData``, or many simulations on ``mujoco.batch``.

A backend is what :class:`~fuzzy_sm.engine.core.Engine` needs of MuJoCo, and no more:

* the bound arrays ``qpos, qvel, ctrl, xfrc_applied, qfrc_applied``, of shape
  ``shape + field shape``, where ``shape`` is ``()`` for one ``MjData`` (a single run,
  whose controller sees the batch shape ``()``) and ``(nsim,)`` for a batch;
* :meth:`reset` to an initial joint state, and ``step()``, one physics step of the
  simulations still running (:meth:`stop` says which: a stopped one is not stepped
  again, so it neither moves nor warns);
* ``warned()``, whether MuJoCo warned about any simulation, and :meth:`unstable`,
  which (MuJoCo resets an unstable simulation and carries on: its warning counters
  are the only trace);
* :attr:`kinematics`, the bodies' current poses and Jacobians for disturbances
  that push at a point or in a body frame, and for configuration-dependent wrench
  maps: the ``MjData`` itself, or a :class:`BatchKinematics` view of the batch's fields;
* :meth:`set_parameters`, which makes simulation i follow its own model after a
  time-varying parameter changed it.

A batch runs on one model: the fields in which the simulations' models differ (a
swept mass, a varied one) become per-simulation fields of the batch (``expand``),
so that 64 simulations hold one copy of the textures no one renders instead of 64.
Only where the models differ in something a batch cannot hold per simulation does
it run each simulation on its own model (``set_models``). See docs/engine.md.
"""

from __future__ import annotations

import copy
import functools

import mujoco
import mujoco.batch
import numpy as np


class SingleBackend:
    """One simulation in one ``MjData``; its arrays are the ``MjData``'s own (``shape == ()``)."""

    nsim = 1
    shape: tuple[int, ...] = ()

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = data = mujoco.MjData(model)
        self.qpos, self.qvel, self.ctrl = data.qpos, data.qvel, data.ctrl
        self.xfrc, self.qfrc = data.xfrc_applied, data.qfrc_applied
        self.act = data.act  # the actuators' activations (a lag's state)
        self.kinematics = data  # the disturbances run mj_kinematics and mj_comPos on it
        self._warnings = data.warning.number
        # Called once per physics step: C functions bound here, not Python methods.
        self.step = functools.partial(mujoco.mj_step, model, data)
        self.warned = self._warnings.any

    def reset(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)

    def stop(self, ids: np.ndarray) -> None:
        """Nothing to do: a stopped single run ends the loop."""

    def unstable(self) -> np.ndarray:
        """``(1,)``: whether MuJoCo warned."""
        return np.array([self._warnings.any()])

    def warning_name(self, sim: int) -> str:
        return _warning_name(np.stack([self.data.warning.lastinfo, self.data.warning.number], axis=-1))

    def set_parameters(self, sim: int, model: mujoco.MjModel) -> None:
        """Nothing to copy: the parameter schedule writes into this very model."""


class BatchBackend:
    """``nsim`` simulations on one ``mujoco.batch.Batch``; arrays ``(nsim, ...)``.

    ``models[i]`` is simulation i's compiled model, all of one layout; ``varied`` names
    the model fields a time-varying parameter writes (they are held per simulation).
    """

    def __init__(self, models: list[mujoco.MjModel], nthread: int = 0, varied: tuple[str, ...] = ()):
        self.models, self.nsim = models, len(models)
        self.shape = (self.nsim,)
        self.model = models[0]
        self.batch = batch = mujoco.batch.Batch(self.model, nsim=self.nsim, nthread=nthread)
        self.fields = _differing_fields(models, varied)
        if self.fields is None:  # they differ beyond what a batch holds per simulation
            batch.set_models(models)
            self.fields = ()
        for name in self.fields:
            rows = batch.expand(name)
            for i, model in enumerate(models):
                rows[i] = _field(model, name)
        self.qpos, self.qvel, self.ctrl = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl")
        self.xfrc, self.qfrc = batch.bind("xfrc_applied"), batch.bind("qfrc_applied")
        self.act = batch.bind("act")
        self._warnings = batch.warning[..., 1]
        self.kinematics = BatchKinematics(self)
        self.active: np.ndarray | None = None  # the simulations still running; None: all
        self.warned = self._warnings.any

    def reset(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        self.batch.reset()
        self.qpos[:], self.qvel[:] = qpos, qvel
        self.active = None

    def step(self) -> None:
        """One physics step of the simulations still running."""
        self.batch.step(self.active)

    def stop(self, ids: np.ndarray) -> None:
        """Only the simulations ``ids`` run from now on."""
        self.active = ids

    def unstable(self) -> np.ndarray:
        """``(nsim,)``: which simulations MuJoCo warned about."""
        return self._warnings.sum(axis=-1) > 0

    def warning_name(self, sim: int) -> str:
        return _warning_name(self.batch.warning[sim])

    def set_parameters(self, sim: int, model: mujoco.MjModel) -> None:
        """Copy simulation ``sim``'s varied model fields from its model into the batch."""
        if self.batch.models is not None:
            return  # the batch reads the simulation's own model, which was written
        for name in self.fields:
            self.batch.expand(name)[sim] = _field(model, name)


class BatchKinematics:
    """The bodies' current kinematics in a batch, ``(nsim, nbody, ...)``, as an ``MjData`` names them.

    :meth:`refresh` computes the position stage (``mj_kinematics``, ``mj_comPos``, ...)
    of the running simulations at their current state; ``xpos, xmat, xipos, xaxis`` are
    the batch's bound fields; :meth:`jac_body_com` is ``mj_jacBodyCom`` per simulation.
    """

    def __init__(self, backend: BatchBackend):
        self.backend, batch = backend, backend.batch
        self.xpos, self.xmat = batch.bind("xpos"), batch.bind("xmat")
        self.xipos, self.xaxis = batch.bind("xipos"), batch.bind("xaxis")

    def refresh(self) -> None:
        self.backend.batch.forward(self.backend.active, stage=mujoco.mjtStage.mjSTAGE_POS)

    def jac_body_com(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        """``(jacp, jacr)``, ``(nsim, 3, nv)`` each, at the body's centre of mass (zero for stopped simulations)."""
        backend = self.backend
        ids = backend.active
        points = self.xipos[:, body] if ids is None else self.xipos[ids, body]
        jacp, jacr = backend.batch.jac(body, points, ids)
        if ids is None:
            return jacp, jacr
        full = np.zeros((2, backend.nsim) + jacp.shape[1:])
        full[0, ids], full[1, ids] = jacp, jacr
        return full[0], full[1]


def _field(model: mujoco.MjModel, name: str) -> np.ndarray:
    return np.asarray(getattr(model.opt, name[4:])) if name.startswith("opt.") else getattr(model, name)


def _differing_fields(models: list[mujoco.MjModel], varied: tuple[str, ...]) -> tuple[str, ...] | None:
    """The model fields in which the models differ, with ``varied``; ``None`` when a field that
    cannot be held per simulation differs (assets: meshes, textures...)."""
    first = models[0]
    fields = set(varied)
    if len(models) == 1:
        return tuple(sorted(fields))
    expandable = mujoco.batch.MODEL_FIELDS
    for name in sorted(expandable):
        values = _field(first, name)
        if any(not np.array_equal(_field(m, name), values, equal_nan=values.dtype.kind == "f") for m in models[1:]):
            fields.add(name)
    for name in dir(first):
        if name.startswith("_") or name in expandable:
            continue
        values = getattr(first, name, None)
        if isinstance(values, np.ndarray) and any(not np.array_equal(getattr(m, name), values) for m in models[1:]):
            return None
    return tuple(sorted(fields))


def varied_fields(model: mujoco.MjModel, specs) -> tuple[str, ...]:
    """The model fields that the parameters' ``set`` writes (found by setting each on a copy)."""
    found = set()
    for spec in specs:
        probe = copy.deepcopy(model)
        spec.set(probe, spec.get(model) * 1.5 + 0.25)
        for name in mujoco.batch.MODEL_FIELDS:
            values = _field(model, name)
            if not np.array_equal(_field(probe, name), values, equal_nan=values.dtype.kind == "f"):
                found.add(name)
    return tuple(sorted(found))


def _warning_name(counters: np.ndarray) -> str:
    """The first warning a simulation raised, from its ``(mjNWARNING, 2)`` counters (lastinfo, number).

    Used where the texts MuJoCo wrote cannot be told apart between the simulations that warned.
    """
    kind = int(np.flatnonzero(counters[:, 1])[0]) if counters[:, 1].any() else None
    if kind is None:
        return "non-finite state"
    return f"{mujoco.mjtWarning(kind).name} (info {int(counters[kind, 0])})"


__all__ = ["BatchBackend", "BatchKinematics", "SingleBackend", "varied_fields"]
