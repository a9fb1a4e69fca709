"""The compiled form of a :class:`~fuzzy_sm.sim.disturbances.DisturbanceSet`: one numba function per structure.

:func:`compile_set` writes, for one simulation, the numba twin of
``DisturbanceSet.apply`` (docs/compiled_expressions.md, "Disturbances") with the
signature of the compiled closed loop::

    disturb(step, t, x (n_states,), qpos (nq,), qvel (nv,), xfrc (nbody, 6) OUT, values (n_log,) OUT,
            model_ptr, data_ptr, *args)

It overwrites ``xfrc`` and ``values`` exactly as ``apply`` does, in the same order:
the acceleration disturbances ``d`` (logged in the plant's channel columns), then
``tau = M(q) delta_qacc(d)`` through the plant's compiled kernels, the joint torques
added to ``tau``, the mapped input loads (``tau += actuator_force(load)``), ``xfrc +=
W tau`` with the constant wrench map ``W`` (docs/models/cartpole.md §5), the loads of a
plant whose inputs are body wrenches (its compiled ``input_wrenches``, which adds), and
the body wrenches. Products and sums keep numpy's order (``matvec``'s sums follow
numpy's pairwise summation, :func:`row_dot`), so the result is bit for bit the
Python one except where an expression calls the C library (see
:mod:`.expression_kernels`).

A push at a point or in a body frame reads the bodies' current kinematics as
``apply`` does: ``mj_kinematics`` and ``mj_comPos`` on ``data_ptr`` (MuJoCo's C
functions, :mod:`fuzzy_sm.compiled`), then the body's position, rotation and centre of
mass copied out by ``mj_local2Global`` (:func:`body_kinematics`).

What has no compiled form makes :func:`compile_set` raise, and ``DisturbanceSet.compiled``
return ``None`` with the reason in ``DisturbanceSet.compiled_reason``: a plugin's signal,
a batch-merged set, a plant without the kernels needed, a configuration-dependent
wrench map, MuJoCo's C library unavailable for a push that needs kinematics.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from .. import compiled as mujoco_c
from ..fuzzy.kernels import njit
# row_dot: the generated kernels call it as _d.row_dot
from ..plants.kernel_parts import MAX_ROW, CompiledPart, compiled_available, row_dot  # noqa: F401
from .expression_kernels import IMPORTS, state_names_map
from .generated import KernelSource

FIXED = ("step", "t", "x", "qpos", "qvel", "xfrc", "values", "model_ptr", "data_ptr")
# mjtSameFrame: mj_local2Global copies the body's frame, or its inertial frame
_SAME_BODY, _SAME_INERTIA = int(mujoco.mjtSameFrame.mjSAMEFRAME_BODY), int(mujoco.mjtSameFrame.mjSAMEFRAME_INERTIA)


def _bind_local_to_global():
    """``mj_local2Global(data, xpos OUT, xmat OUT, pos, quat, body, sameframe)`` for numba (pointers as integers)."""
    if mujoco_c.UNAVAILABLE:
        return None
    from numba import types

    pointer = types.intp
    return types.ExternalFunction("mj_local2Global", types.void(types.int64, pointer, pointer, pointer, pointer,
                                                                 types.intc, types.uint8))


mj_local2Global = _bind_local_to_global()
mj_kinematics, mj_comPos = mujoco_c.mj_kinematics, mujoco_c.mj_comPos


@njit
def held(table, index):
    """``table[index]``, or NaN past its end (a run longer than the table: it diverges, it reads no memory)."""
    if 0 <= index < table.shape[0]:
        return table[index]
    return math.nan


@njit
def body_kinematics(data_ptr, body, position, rotation, com, scratch):
    """The body's ``xpos`` (3,), ``xmat`` (9,) and ``xipos`` (3,) copied out of the ``MjData`` at ``data_ptr``.

    ``mj_local2Global`` with a "same frame" code copies them exactly; ``scratch`` is ``(16,)``
    (the unused local position and quaternion, and the inertial rotation).
    """
    zero, quat, inertial = scratch[0:3], scratch[3:7], scratch[7:16]
    quat[0] = 1.0
    mj_local2Global(data_ptr, position.ctypes.data, rotation.ctypes.data, zero.ctypes.data, quat.ctypes.data,
                    body, _SAME_BODY)
    mj_local2Global(data_ptr, com.ctypes.data, inertial.ctypes.data, zero.ctypes.data, quat.ctypes.data,
                    body, _SAME_INERTIA)


@njit
def mujoco_kinematics(model_ptr, data_ptr):
    """``mj_kinematics`` then ``mj_comPos``: the bodies' frames and centres of mass at the current ``qpos``."""
    mj_kinematics(model_ptr, data_ptr)
    mj_comPos(model_ptr, data_ptr)


class _Unsupported(Exception):
    """Why a set has no compiled form (its message is the reason shown)."""


def compile_set(disturbances, plant, steps: int | None) -> CompiledPart:
    """The compiled ``disturb`` of ``disturbances`` for ``plant``, over a run of ``steps`` physics steps
    (needed only to tabulate random signals).

    Raises :class:`ValueError` with the reason when the set has no compiled form.
    """
    try:
        return _Generator(disturbances, plant, steps).part()
    except _Unsupported as why:
        raise ValueError(str(why)) from None


class _Generator:
    """Writes the kernel of one set: each ``_emit_*`` writes one group of ``apply`` in its order."""

    def __init__(self, disturbances, plant, steps: int | None):
        if not compiled_available():
            raise _Unsupported("compiled kernels are off (numba missing or FUZZY_SM_BACKEND=numpy)")
        self.set, self.plant, self.steps = disturbances, plant, steps
        self.source = KernelSource("disturbances", FIXED, IMPORTS + "import math\n"
                                   "import fuzzy_sm.sim.disturbance_kernels as _d\n")
        self.names = state_names_map(plant.state_names)
        self.nv = disturbances.model.nv
        if self.nv > MAX_ROW:
            raise _Unsupported(f"{self.nv} degrees of freedom: numpy's summation order is followed up to {MAX_ROW}")

    def part(self) -> CompiledPart:
        s = self.set
        self.source.line("xfrc[:, :] = 0.0")
        self.source.line("values[:] = 0.0")
        if s.map is not None and not s.map.constant:
            raise _Unsupported("the wrench map depends on the configuration: not compiled")
        if s.needs_kinematics:
            if mj_local2Global is None:
                raise _Unsupported(f"a push at a point or in a body frame needs MuJoCo's C functions: "
                                   f"{mujoco_c.UNAVAILABLE}")
            self.source.line("_d.mujoco_kinematics(model_ptr, data_ptr)")
        if s.map is not None:
            self._emit_mapped()
        if s.wrenched_inputs and s.loads:
            self._emit_wrenched_loads()
        self._emit_wrenches()
        return CompiledPart(self.source.function(), tuple(self.source.args))

    # --- pieces ----------------------------------------------------------------------
    def _scalar(self, value, prefix: str) -> str:
        if np.ndim(value) != 0:
            raise _Unsupported("the set carries a batch axis (a merged sweep): each run's own set is compiled")
        return self.source.argument(float(value), prefix)

    def _window(self, disturbance) -> tuple[str, str, tuple[int, int] | None]:
        """``(first, stop)`` argument names and the steps of the window this run reaches (``None``: unknown)."""
        w = disturbance.window
        first, stop = self.source.argument(int(w.first), "first"), self.source.argument(int(w.stop), "stop")
        reached = None if self.steps is None else (int(w.first), int(min(w.stop, max(self.steps, w.first))))
        return first, stop, reached

    def _signal(self, signal, first: str, window) -> str:
        if window is None and hasattr(signal, "table"):
            raise _Unsupported("a random signal is tabulated for the whole run: its number of physics steps "
                               "(steps=) is needed")
        code = signal.compiled_code(self.source, self.names, first, window)
        if code is None:
            raise _Unsupported(f"the signal {type(signal).__name__} has no compiled form")
        return code

    def _kernel(self, method: str) -> tuple[str, list[str]]:
        """``(alias, argument names)`` of the plant's ``compiled_<method>()`` part, imported by name."""
        part = getattr(self.plant, f"compiled_{method}", lambda: None)()
        if part is None:
            raise _Unsupported(f"the plant {type(self.plant).__name__} has no compiled {method}")
        alias = self.source.use(part.function)
        if alias is None:
            raise _Unsupported(f"the plant's compiled {method} is not a top-level function: it cannot be cached")
        return alias, self.source.arguments(part.args, "p")

    def _work(self, shape) -> str:
        return self.source.argument(np.zeros(shape), "work")

    def _emit_channels(self, disturbances, out: str, column: int, flag: str) -> int:
        """Joint torques or input loads into ``out`` (logged from ``column``); sets ``flag``; the next column."""
        line = self.source.line
        for d in disturbances:
            first, stop, window = self._window(d)
            scale = self._scalar(d.scale, "scale")
            line(f"if {first} <= step < {stop}:")
            for index, signal in d.channels.items():
                line(f"value = {scale} * {self._signal(signal, first, window)}", 2)
                line(f"{out}[{index}] += value", 2)
                line(f"values[{column}] = value", 2)
                line(f"{flag} = True", 2)
                column += 1
            if not d.channels:
                line("pass", 2)
        return column

    def _emit_mapped(self) -> None:
        s, line, nv = self.set, self.source.line, self.nv
        tau = self._work(nv)
        line("active = False")
        line(f"{tau}[:] = 0.0")
        if s.accelerations:
            for d in s.accelerations:
                first, stop, window = self._window(d)
                scale = self._scalar(d.scale, "scale")
                line(f"if {first} <= step < {stop}:")
                for index, signal in d.channels.items():
                    line(f"values[{index}] += {scale} * {self._signal(signal, first, window)}", 2)
                line("active = True", 2)
            to_qacc, qacc_args = self._kernel("disturbance_to_qacc")
            mass, mass_args = self._kernel("mass_matrix")
            delta, matrix = self._work(nv), self._work((nv, nv))
            line("if active:")
            line(f"{to_qacc}(values[0:{s.n_channels}], {delta}, {', '.join(qacc_args)})", 2)
            line(f"{mass}(qpos, {matrix}, {', '.join(mass_args)})", 2)
            line(f"for i in range({nv}):", 2)
            line(f"{tau}[i] = _d.row_dot({matrix}[i], {delta}, {nv})", 3)
        column = self._emit_channels(s.torques, tau, s.n_channels, "active")
        if s.loads:
            load, force = self._emit_loads(column), self._work(nv)
            actuator, actuator_args = self._kernel("actuator_force")
            line("if loaded:")
            line(f"{actuator}({load}, {force}, {', '.join(actuator_args)})", 2)
            line(f"for i in range({nv}):", 2)
            line(f"{tau}[i] += {force}[i]", 3)
            line("active = True", 2)
        wrench_map = self.source.argument(np.ascontiguousarray(s.map.matrix, dtype=float), "map")
        line("if active:")
        line(f"for row in range({s.model.nbody * 6}):", 2)
        line(f"xfrc[row // 6, row % 6] += _d.row_dot({wrench_map}[row], {tau}, {nv})", 3)

    def _emit_loads(self, column: int) -> str:
        """The input loads of the step into a work array (logged from ``column``), ``loaded`` if any is
        active, as :meth:`DisturbanceSet._loads`; the array's name."""
        load = self._work(self.plant.n_inputs)
        self.source.line(f"{load}[:] = 0.0")
        self.source.line("loaded = False")
        self._emit_channels(self.set.loads, load, column, "loaded")
        return load

    def _emit_wrenched_loads(self) -> None:
        s, line = self.set, self.source.line
        load = self._emit_loads(len(s.log_names) - len(s.wrenches) - sum(len(d.channels) for d in s.loads))
        wrenches, wrench_args = self._kernel("input_wrenches")
        line("if loaded:")
        line(f"{wrenches}(qpos, {load}, xfrc, {', '.join(wrench_args)})", 2)

    def _emit_wrenches(self) -> None:
        s, line = self.set, self.source.line
        offset = len(s.log_names) - len(s.wrenches)
        for i, d in enumerate(s.wrenches):
            first, stop, window = self._window(d)
            scale = self._scalar(d.scale, "scale")
            force, torque = (self.source.argument(np.asarray(v, dtype=float).copy(), "wrench")
                             for v in (d.force, d.torque))
            line(f"if {first} <= step < {stop}:")
            line(f"f0, f1, f2 = {scale} * {force}[0], {scale} * {force}[1], {scale} * {force}[2]", 2)
            line(f"m0, m1, m2 = {scale} * {torque}[0], {scale} * {torque}[1], {scale} * {torque}[2]", 2)
            if d.needs_kinematics:
                self._emit_kinematic_wrench(d)
            if d.amplitude is not None:
                line(f"amplitude = {self._signal(d.amplitude, first, window)}", 2)
                line("f0, f1, f2, m0, m1, m2 = (amplitude * f0, amplitude * f1, amplitude * f2, amplitude * m0, "
                     "amplitude * m1, amplitude * m2)", 2)
            for k, name in enumerate(("f0", "f1", "f2", "m0", "m1", "m2")):
                line(f"xfrc[{int(d.body)}, {k}] += {name}", 2)
            line(f"values[{offset + i}] = math.sqrt(((0.0 + f0 * f0) + f1 * f1) + f2 * f2)", 2)

    def _emit_kinematic_wrench(self, d) -> None:
        """The body-frame rotation and the moment of a force off the centre of mass, as ``BodyWrench.wrench``."""
        line = self.source.line
        position, rotation, com = self._work(3), self._work(9), self._work(3)
        line(f"_d.body_kinematics(data_ptr, {int(d.body)}, {position}, {rotation}, {com}, {self._work(16)})", 2)
        R = [[f"{rotation}[{3 * i + j}]" for j in range(3)] for i in range(3)]

        def rotate(v):  # matvec(R, v): each row summed from 0.0, as numpy sums three terms
            return ", ".join(f"((0.0 + {R[i][0]} * {v[0]}) + {R[i][1]} * {v[1]}) + {R[i][2]} * {v[2]}"
                             for i in range(3))

        if d.frame == "body":
            line(f"f0, f1, f2 = {rotate(('f0', 'f1', 'f2'))}", 2)
            line(f"m0, m1, m2 = {rotate(('m0', 'm1', 'm2'))}", 2)
        if d.point is not None:
            point = self.source.argument(np.asarray(d.point, dtype=float).copy(), "point")
            line(f"r0, r1, r2 = {rotate(tuple(f'{point}[{k}]' for k in range(3)))}", 2)
            line(f"r0, r1, r2 = ({position}[0] + r0) - {com}[0], ({position}[1] + r1) - {com}[1], "
                 f"({position}[2] + r2) - {com}[2]", 2)
            line("m0, m1, m2 = m0 + (r1 * f2 - r2 * f1), m1 + (r2 * f0 - r0 * f2), m2 + (r0 * f1 - r1 * f0)", 2)


__all__ = ["FIXED", "MAX_ROW", "body_kinematics", "compile_set", "held", "mujoco_kinematics", "row_dot"]
