"""A ``dm_control.mujoco.Physics`` that lets its task act before every physics step.

dm_control's ``Environment.step`` hands the whole control period to
``physics.step(n_sub_steps)``. A scenario's disturbances, passive joint forces and
time-varying parameters depend on the state at the start of *each* physics step, as
in a run (docs/engine.md), so :meth:`ScenarioPhysics.step` calls a hook before every
``mj_step``; it also turns MuJoCo's warnings (MuJoCo resets an unstable simulation
and carries on) into a flag the task reads, instead of dm_control's exception, so
that an unstable episode ends with a last time step rather than an error (docs/envs.md).
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
from dm_control.mujoco import Physics, wrapper


class ScenarioPhysics(Physics):
    """The physics of one scenario's compiled model, stepped one ``mj_step`` at a time.

    Attributes
    ----------
    before_substep : callable or None
        ``before_substep(j) -> bool``, called before the ``j``-th physics step of a
        :meth:`step`; returning false leaves the rest of the period unstepped (the
        episode has ended inside it).
    warnings : list of str
        What MuJoCo said during the last :meth:`step`; empty when it said nothing.
    """

    @classmethod
    def of_model(cls, model: mujoco.MjModel) -> "ScenarioPhysics":
        """A physics over ``model`` itself (not a copy): a parameter schedule writes into it."""
        return cls(wrapper.MjData(mujoco.MjData(model)))

    def _reload_from_data(self, data) -> None:
        self.before_substep: Callable[[int], bool] | None = None
        self.warnings: list[str] = []
        super()._reload_from_data(data)

    def step(self, nstep: int = 1) -> None:
        """``nstep`` physics steps, ``before_substep(j)`` before each; MuJoCo's warnings into :attr:`warnings`."""
        model, data = self.model.ptr, self.data.ptr
        counts = data.warning.number
        before = counts.copy()
        said: list[str] = []
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(said.append)  # kept for the task's message, not printed
        try:
            hook = self.before_substep
            with np.errstate(all="ignore"):  # a diverging state is judged by the task, not warned about
                for j in range(nstep):
                    if hook is not None and not hook(j):
                        break
                    mujoco.mj_step(model, data)
        finally:
            mujoco.set_mju_user_warning(previous)
        raised = np.flatnonzero(counts > before)
        # Without a text (another handler took it), the first warning by name, as a run words it.
        named = [f"{mujoco.mjtWarning(kind).name} (info {int(data.warning.lastinfo[kind])})" for kind in raised[:1]]
        self.warnings = ([text.strip() for text in said] or named) if len(raised) else []


__all__ = ["ScenarioPhysics"]
