"""The compiled form of a :class:`~fuzzy_sm.sim.variations.ParameterSchedule`: one numba function per structure.

:func:`compile_schedule` writes, for one simulation, the numba twin of
``ParameterSchedule.apply`` (docs/engine.md, "The compiled path") with the signature
the compiled closed loop calls once per physics step::

    schedule(step, t, x (n_states,), current (n_p,) INOUT, report (2,) OUT, *args) -> int

In the order of the scenario's variations, each parameter's signal is evaluated at
``(step, t, x)``; a value different from ``current[i]`` (the value last written) is
checked against the parameter's domain, written into the model's fields exactly as
the parameter's ``set`` writes them, and kept in ``current[i]``. The first value that
leaves its domain is put in ``report[0]`` and its variation's index returned (the
variations before it in that step are written, as ``apply`` leaves them); ``-1`` when
every value was taken.

How a parameter's ``set`` writes the model is found by probing it (:func:`write_plan`):
the elements of the model's arrays it changes, each written as ``scale * value`` for a
constant ``scale`` (``body_mass[i] = m``; half a link's length into a geom's size;
``-g`` into ``opt.gravity[2]``). The plan is checked to give the model ``set`` gives,
bit for bit, for several values; a setter that writes anything else (a scalar option,
a value computed otherwise) has no compiled form. The kernel writes through views of
the ``MjModel``'s own arrays, so MuJoCo's next step reads the new values, as it does on
the Python path.
"""

from __future__ import annotations

import copy
import functools
from typing import NamedTuple

import mujoco
import numpy as np

from ..plants.kernel_parts import CompiledPart, compiled_available
from .expression_kernels import IMPORTS, state_names_map
from .generated import KernelSource

FIXED = ("step", "t", "x", "current", "report")
#: Values a parameter's ``set`` is probed with (checked bit for bit), relative to its value in the model.
PROBES = (1.5, 0.37, 2.75)


class Write(NamedTuple):
    """One element a parameter's ``set`` writes: ``field.flat[index] = scale * value``."""

    field: str  # an MjModel array, or ``opt.<name>`` for an array of its options
    index: int
    scale: float


@functools.lru_cache(maxsize=None)
def _array_names(model_type: type, option_type: type) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
    """The names of ``MjModel``'s array attributes, of its options' arrays and of its options' numbers
    (the same for every model: looked up once)."""
    probe = mujoco.MjModel.from_xml_string("<mujoco/>")
    arrays = tuple(n for n in dir(probe) if not n.startswith("_") and isinstance(getattr(probe, n, None), np.ndarray))
    options = [(n, getattr(probe.opt, n, None)) for n in dir(probe.opt) if not n.startswith("_")]
    return (arrays, tuple(n for n, v in options if isinstance(v, np.ndarray)),
            tuple(n for n, v in options if isinstance(v, (float, int)) and not isinstance(v, bool)))


def _names(model: mujoco.MjModel):
    return _array_names(type(model), type(model.opt))


def model_arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """The model's float arrays by name (``opt.gravity`` for the options'), views of its own memory."""
    arrays, option_arrays, _ = _names(model)
    found = {name: getattr(model, name) for name in arrays}
    found.update({f"opt.{name}": getattr(model.opt, name) for name in option_arrays})
    return {name: value for name, value in found.items() if value.dtype == np.float64}


def _snapshot(model: mujoco.MjModel) -> dict[str, bytes]:
    """Every array and numeric option of ``model`` as bytes (what a comparison of two models reads)."""
    arrays, option_arrays, option_numbers = _names(model)
    state = {name: getattr(model, name).tobytes() for name in arrays}
    state.update({f"opt.{name}": getattr(model.opt, name).tobytes() for name in option_arrays})
    state.update({f"opt.{name}": np.asarray(getattr(model.opt, name)).tobytes() for name in option_numbers})
    return state


#: Plans found, by parameter and model structure (a sweep's runs share them).
_PLANS: dict = {}


def _structure(model: mujoco.MjModel) -> tuple:
    """What the elements a setter writes depend on: the model's names and sizes (not its values)."""
    return (bytes(model.names), tuple(getattr(model, n) for n in dir(model)
                                      if n.startswith("n") and isinstance(getattr(model, n, None), int)))


def write_plan(model: mujoco.MjModel, parameter) -> tuple[Write, ...] | None:
    """How ``parameter.set`` writes ``model``: the elements it changes and their scales, or ``None``
    when its writes are not of that form.

    ``set`` is called on a copy of the model with several values; after each, the copy must
    equal the model with only the plan's elements written, bit for bit (every array and
    numeric option compared). A setter finds what it writes by the model's names (a body's
    id, a numeric's address), so the plan is kept for models of the same names and sizes.
    """
    key = (parameter, _structure(model))
    if key not in _PLANS:
        _PLANS[key] = _probe(model, parameter)
    return _PLANS[key]


def _probe(model: mujoco.MjModel, parameter) -> tuple[Write, ...] | None:
    """:func:`write_plan`, found by calling the setter on a copy of ``model``."""
    base = parameter.get(model)
    values = [base * factor + 0.25 for factor in PROBES]
    before = model_arrays(model)
    probe = copy.deepcopy(model)
    parameter.set(probe, values[0])
    plan = []
    for name, after in model_arrays(probe).items():
        flat, old = after.reshape(-1), before[name].reshape(-1)
        for index in np.flatnonzero(flat != old):
            plan.append(Write(name, int(index), float(flat[index] / values[0])))
    original = _snapshot(model)
    for value in values:
        parameter.set(probe, value)
        expected = dict(original)
        for name in {write.field for write in plan}:
            field = before[name].copy().reshape(-1)
            for write in plan:
                if write.field == name:
                    field[write.index] = value if write.scale == 1.0 else write.scale * value
            expected[name] = field.tobytes()
        if _snapshot(probe) != expected:
            return None
    return tuple(plan)


def apply_plan(model: mujoco.MjModel, plan, value: float) -> None:
    """Write ``value`` into ``model`` as the plan says (the plan's numpy form)."""
    arrays = model_arrays(model)
    for write in plan:
        arrays[write.field].reshape(-1)[write.index] = value if write.scale == 1.0 else write.scale * value


class _Unsupported(Exception):
    """Why a schedule has no compiled form (its message is the reason shown)."""


def compile_schedule(schedule, steps: int) -> CompiledPart:
    """The compiled ``schedule`` of ``schedule`` over a run of ``steps`` physics steps (which tabulates
    its random signals). Raises :class:`ValueError` with the reason when it has no compiled form."""
    if not compiled_available():
        raise ValueError("compiled kernels are off (numba missing or FUZZY_SM_BACKEND=numpy)")
    source = KernelSource("schedule", FIXED, IMPORTS + "import fuzzy_sm.sim.disturbance_kernels as _d\n")
    names = state_names_map(schedule.plant.state_names)
    first = source.argument(0, "first")  # every physics step evaluates the signals, from step 0 on
    arrays = model_arrays(schedule.model)
    fields: dict[str, str] = {}
    for i, (spec, variation) in enumerate(zip(schedule.specs, schedule.variations, strict=True)):
        plan = write_plan(schedule.model, spec)
        if plan is None:
            raise ValueError(f"{variation.name}'s setter writes the model otherwise than as scaled copies "
                             "of its value")
        code = variation.signal.compiled_code(source, names, first, (0, steps))
        if code is None:
            raise ValueError(f"{variation.name}'s signal {type(variation.signal).__name__} has no compiled form")
        source.line(f"value = {code}")
        source.line(f"if value != current[{i}]:")
        if spec.positive:
            source.line("if not value > 0.0:", 2)
            source.line("report[0] = value", 3)
            source.line(f"return {i}", 3)
        for write in plan:
            if write.field not in fields:
                fields[write.field] = source.argument(_flat_view(arrays[write.field], write.field), "field")
            index = source.argument(write.index, "index")
            if write.scale == 1.0:
                source.line(f"{fields[write.field]}[{index}] = value", 2)
            else:
                source.line(f"{fields[write.field]}[{index}] = {source.argument(write.scale, 'scale')} * value", 2)
        source.line(f"current[{i}] = value", 2)
    source.line("return -1")
    return CompiledPart(source.function(), tuple(source.args))


def live_part(part: CompiledPart, varied: CompiledPart, fixed: tuple[str, ...], start: np.ndarray,
              perturbed: np.ndarray, current: np.ndarray) -> CompiledPart | str:
    """``part`` reading the varied parameters from ``current`` (``(n_p,)``) at every call, or why it cannot.

    ``part`` is a plant part built with the parameters at ``start`` (``(n_p,)``), ``varied`` the same
    part built from a model with the parameters at ``perturbed``. An argument that differs between
    the two must be one parameter's value in both (a mass the plant reads as it is, ``m1 =
    body_mass[1]``); the returned part is a kernel that passes ``current[i]`` in its place and
    the other arguments as they are, so that the part follows the schedule as the Python
    path's plant does when it re-reads the model. Anything else (a constant computed from
    a parameter, an array that changes) is refused, in one line.
    """
    if len(part.args) != len(varied.args):
        return "its arguments change in number"
    bound = {}
    for position, (a, b) in enumerate(zip(part.args, varied.args, strict=True)):
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            if np.shape(a) != np.shape(b) or not np.array_equal(a, b):
                return "an array of its constants changes with them"
        elif a != b:
            matches = [i for i in range(start.shape[0]) if a == start[i] and b == perturbed[i]]
            if len(matches) != 1:
                return "a constant computed from them"
            bound[position] = matches[0]
    if not bound:
        return part
    source = KernelSource("live", fixed)
    callee = source.use(part.function)
    if callee is None:
        return "its kernel is not a top-level function"
    live = source.argument(current, "current")
    names = [f"{live}[{bound[i]}]" if i in bound else source.argument(value, "a")
             for i, value in enumerate(part.args)]
    source.line(f"return {callee}({', '.join(fixed + tuple(names))})")
    return CompiledPart(source.function(), tuple(source.args))


def _flat_view(array: np.ndarray, name: str) -> np.ndarray:
    """``array`` as a flat view of the model's own memory (a copy would leave the model unchanged)."""
    flat = array.reshape(-1)
    if not np.shares_memory(flat, array):  # pragma: no cover - MjModel arrays are C-contiguous
        raise ValueError(f"the model's {name} is not contiguous")
    return flat


__all__ = ["FIXED", "PROBES", "Write", "apply_plan", "compile_schedule", "live_part", "model_arrays",
           "write_plan"]
