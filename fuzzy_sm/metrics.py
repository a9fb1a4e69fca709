"""Performance metrics of a run, computed from the control-rate log.

Integrals use the trapezoidal rule over the logged samples (docs/metrics.md §1).
Per tracked output, with the tracking error ``e = x - r``:

* ``iae = int |e| dt``, ``itae = int t |e| dt``, ``ise = int e^2 dt``,
  ``rmse = sqrt(mean(e^2))`` (over the samples);
* ``settling_time``: the last time ``|e|`` exceeds the band (docs/metrics.md §2);
  ``0`` if it never does, ``None`` if it still does at the last sample (not settled);
* ``overshoot``: how far the error goes past zero on the opposite side of its
  initial value, in % of ``|e(0)|``. For a set-point step this is the classical
  overshoot; ``None`` when ``e(0) = 0``;
* ``late_max_error``: ``max |e|`` over the last ``late_window`` seconds (10 s by
  default): the residual error once transients are over.

For the control ``u``: ``isv = int u^2 dt`` (integral of squared value, paper 002's
Table 1), ``max_abs`` (the largest ``|u|``), ``chattering`` and its name on the bench,
``total_variation_rate``, the total variation ``sum |du|`` per second of run, and
``high_frequency_fraction``, the fraction of the spectral power of ``u`` (its mean
removed) above ``metrics.chatter_frequency`` (docs/metrics.md §3). With an ``actuators:``
section they read the applied force (the log's ``u_applied``), otherwise the commanded
``u``. For an input whose actuator clamps (the scenario's ``actuators.saturation``, or
MuJoCo's ``ctrlrange``, ``forcerange``; docs/metrics.md §3.1): ``saturated_fraction``,
the fraction of control periods whose command is clamped, and ``max_applied``, the largest
``|force|`` applied, both computed from the commanded ``u`` through the clamps
(:class:`fuzzy_sm.plants.actuators.Actuator`); an input without limits has neither.

Each metric is registered in :data:`fuzzy_sm.registry.METRICS` at the end of this
module, with its labels; the metrics documents, ``compare``'s table, the command
line's table and the checks of claim paths read the registry, so a metric is named
in one place. :func:`register_metric` adds one (from a plugin, say).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import chunked
from .log import Log
from .registry import METRICS


# The integrals and sums below are evaluated a block at a time (fuzzy_sm.chunked): the same bits as numpy's
# whole-array np.trapezoid / np.sum, without a whole-column temporary per operation (docs/reliability.md).

def _f64(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64)


def iae(t, e) -> float:
    e = _f64(e)
    return chunked.trapezoid(t, lambda s: np.abs(e[s]))


def itae(t, e) -> float:
    e = _f64(e)
    return chunked.trapezoid(t, lambda s: t[s] * np.abs(e[s]))


def ise(t, e) -> float:
    e = _f64(e)
    return chunked.trapezoid(t, lambda s: np.square(e[s]))


def rmse(e) -> float:
    """``sqrt(mean(e^2))``; numpy's mean is the pairwise sum over ``n`` (``numpy/_core/_methods.py``)."""
    e = _f64(e)
    if not len(e):
        return math.nan
    return float(np.sqrt(chunked.pairwise_sum(len(e), lambda a, b: np.square(e[a:b])) / len(e)))


def settling_time(t, e, band: float) -> float | None:
    """Last time ``|e| > band``; 0 if never, ``None`` if still outside at the end."""
    e = np.asarray(e)
    last = chunked.last_true(len(e), lambda s: np.abs(e[s]) > band)
    if last is None:
        return 0.0
    if last == len(e) - 1:
        return None
    return float(t[last])


def overshoot(e) -> float | None:
    """Peak excursion of ``e`` beyond zero, opposite to ``e(0)``, in % of ``|e(0)|``."""
    e = np.asarray(e)
    if len(e) == 0 or e[0] == 0:
        return None
    side = -np.sign(e[0])
    return float(max(0.0, chunked.maximum(len(e), lambda s: side * e[s])) / abs(e[0]) * 100.0)


def isv(t, u) -> float:
    """``int u^2 dt`` of one input."""
    u = _f64(u)
    return chunked.trapezoid(t, lambda s: np.square(u[s]))


def max_abs(u) -> float:
    u = np.asarray(u)
    return chunked.maximum(len(u), lambda s: np.abs(u[s])) if len(u) else math.nan


def chattering(t, u) -> float:
    """Total variation ``sum |du|`` per second of run."""
    u = _f64(u)
    duration = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    variation = float(chunked.pairwise_sum(len(u) - 1, lambda a, b: np.abs(np.diff(u[a:b + 1])))) \
        if len(u) > 1 else 0.0
    return variation / duration if duration > 0 else 0.0


def high_frequency_fraction(t, u, frequency: float) -> float | None:
    """The fraction of the spectral power of ``u`` ``(n,)`` (its mean removed) above ``frequency`` Hz.

    ``|U_j|^2`` of the real FFT of the uniformly sampled ``u`` at ``f_j = j / (n dt)``: the power at
    ``f_j > frequency`` over the power at every ``f_j > 0`` (docs/metrics.md §3). ``0`` for a constant
    ``u``; ``None`` when ``frequency`` is at or above the Nyquist frequency (nothing above it is sampled)
    or the log is shorter than two samples.
    """
    if len(u) < 2:
        return None
    dt = float(t[1] - t[0])
    if not dt > 0 or frequency >= 0.5 / dt:
        return None
    # One whole-column FFT (no blockwise form has its bits); each temporary is dropped as soon as it is used.
    spectrum = np.fft.rfft(np.asarray(u, dtype=float) - np.mean(u))
    power = np.abs(spectrum)
    del spectrum
    np.square(power, out=power)  # the bits of ``** 2``: numpy computes a square for that power
    f = np.fft.rfftfreq(len(u), dt)
    total = float(power[1:].sum())
    return float(power[f > frequency].sum()) / total if total > 0 else 0.0


def late_max_abs(t, e, window: float) -> float | None:
    """``max |e|`` over the last ``window`` seconds of the log."""
    if len(t) == 0:
        return None
    return float(np.abs(np.asarray(e)[t >= t[-1] - window]).max())


def saturated_fraction(u, actuator) -> float:
    """The fraction of samples of ``u`` ``(n,)`` that ``actuator``'s clamps change (docs/metrics.md §3.1)."""
    return float(np.mean(actuator.saturated(u))) if len(u) else math.nan


def max_applied(u, actuator) -> float:
    """The largest ``|force|`` MuJoCo applies for the commands ``u`` ``(n,)`` (docs/metrics.md §3.1)."""
    return max_abs(actuator.applied(u))


@dataclass(frozen=True)
class MetricContext:
    """What a metric may need besides its signal: the settling band of the output, the late window,
    and an input's actuator (an :class:`~fuzzy_sm.plants.actuators.Actuator`, ``None`` when unknown)."""

    band: float = 0.01
    late_window: float = 10.0
    actuator: object | None = None
    #: ``metrics.chatter_frequency`` (Hz) of ``high_frequency_fraction``.
    chatter_frequency: float = 20.0
    #: The commanded ``u`` ``(n,)`` of the input, where the signal a metric reads is the applied force.
    commanded: np.ndarray | None = None


@dataclass(frozen=True)
class Metric:
    """A registered metric (see :data:`fuzzy_sm.registry.METRICS`).

    ``kind`` is ``"output"`` (``function(t, e, context)`` of a tracked output's error
    ``e = x - r``, both ``(n,)``) or ``"control"`` (``function(t, u, context)`` of one
    input ``(n,)``). ``function`` returns a float, or ``None`` where the metric does
    not exist (``missing`` says how a table shows that). ``column`` puts it in the
    command line's table, ``row`` (with ``rank`` for its place) in ``compare``'s
    (``input_row``, a template of ``{input}``, adds a row per input when there are
    several); ``combine`` says how a control metric of several inputs adds up (``sum`` or ``max``).
    A ``limited`` control metric exists only for an input whose actuator MuJoCo clamps
    (``context.actuator.limited``): absent from ``metrics.json`` otherwise.
    """

    kind: str
    function: Callable
    label: str
    column: str | None = None
    row: str | None = None
    rank: int = 100
    missing: str | None = None
    combine: str = "sum"
    input_row: str | None = None  # compare's row of one input of several, a template of {input}
    unit: str = ""  # as the command line's caption shows it after the value
    limited: bool = False  # only for an input with actuator limits

    def __post_init__(self):
        if self.kind not in ("output", "control"):
            raise ValueError(f"a metric's kind is 'output' or 'control', not {self.kind!r}")
        if self.combine not in ("sum", "max"):
            raise ValueError(f"a control metric combines by 'sum' or 'max', not {self.combine!r}")
        if not callable(self.function):  # refused at registration, not skipped or failing in every run
            raise ValueError(f"a metric's function is function(t, e_or_u, context) -> float, not "
                             f"{type(self.function).__name__}")


def register_metric(name: str, function: Callable, *, kind: str = "output", label: str = "", column: str | None = None,
                    row: str | None = None, rank: int = 100, missing: str | None = None, combine: str = "sum",
                    input_row: str | None = None, unit: str = "", limited: bool = False,
                    replace: bool = False) -> Metric:
    """Add a metric to every run's ``metrics.json`` (and, with ``row``, to ``compare``'s table).

    ``function(t, e, context)`` is called once per tracked output (``kind="output"``) or once
    per input (``kind="control"``) at the end of every run, and returns a float, or ``None``
    where the metric does not exist for that run (``missing`` says how tables show it):

    * ``t``: the log's sample times in seconds, a float array ``(n,)`` (one sample per control period);
    * ``e``: for an output metric, the tracking error ``e = x - r`` of one output ``(n,)``; for a
      control metric, that input's ``u`` ``(n,)`` (the force applied, ``u_applied``, when the
      scenario has an ``actuators:`` section, else the commanded ``u``);
    * ``context``: a :class:`MetricContext`: ``band`` (the output's settling band), ``late_window``
      (seconds), ``actuator`` (the input's :class:`~fuzzy_sm.plants.actuators.Actuator`, or ``None``),
      ``chatter_frequency`` (Hz) and ``commanded`` (the commanded ``u`` where ``e`` is the applied force).

    An output metric appears as ``outputs.<output>.<name>``, a control metric as
    ``control.<name>`` (and ``control.<input>.<name>`` with several inputs); claims,
    ``expect`` blocks and sweeps may then name it. ``label``, ``column``, ``row``, ``rank``,
    ``combine``, ``input_row``, ``unit`` and ``limited`` are those of :class:`Metric`; a taken
    ``name`` needs ``replace=True``. Example (``docs/examples/my_controller.py``)::

        register_metric("mean_abs_error", lambda t, e, context: float(np.mean(np.abs(e))) if len(e) else None,
                        label="mean |e|", row="mean |e|", rank=7)
    """
    metric = Metric(kind, function, label or name, column, row, rank, missing, combine, input_row, unit, limited)
    METRICS.register(name, metric, label=metric.label, replace=replace)
    return metric


def metrics_of(kind: str) -> list[tuple[str, Metric]]:
    """The registered metrics of one kind, in the order of registration (that of ``metrics.json``)."""
    return [(entry.name, entry.value) for entry in METRICS.entries() if entry.value.kind == kind]


def output_metrics(t, e, band: float, late_window: float = 10.0) -> dict:
    """Every registered output metric of one tracked output's error ``e`` ``(n,)``."""
    context = MetricContext(band, late_window)
    return {name: metric.function(t, e, context) for name, metric in metrics_of("output")}


def control_metrics(t, u, actuator=None, chatter_frequency: float = 20.0, commanded=None) -> dict:
    """Every registered control metric of one input ``u`` ``(n,)``; the ``limited`` ones only when
    ``actuator`` (an :class:`~fuzzy_sm.plants.actuators.Actuator`) clamps. ``commanded`` is the
    commanded input where ``u`` is the applied force (``actuators:``; the saturation is the command's)."""
    context = MetricContext(actuator=actuator, chatter_frequency=chatter_frequency, commanded=commanded)
    limited = actuator is not None and actuator.limited
    return {name: metric.function(t, u, context) for name, metric in metrics_of("control")
            if limited or not metric.limited}


def compute(log: Log, output_names, reference_names, settling_band: dict[str, float], late_window: float = 10.0,
            actuators=None, chatter_frequency: float = 20.0) -> dict:
    """``{"outputs": {name: {...}}, "control": {...}}`` for a log (see module docstring).

    With several inputs, ``control`` holds the totals (each metric combined over
    the inputs that have it as it says: ISV and chattering summed, the peak the
    largest) and one entry per input. ``actuators`` are the inputs' actuators in
    order (:func:`fuzzy_sm.plants.actuators.actuators_of`), ``None`` when unknown. The control
    metrics read the applied force where the log has it (``u_applied``), else the commanded ``u``.
    """
    t = log.t
    outputs = {}
    for output, ref in zip(output_names, reference_names):
        outputs[output] = output_metrics(t, log.difference(output, ref), settling_band[output], late_window)
    actuators = actuators if actuators is not None else [None] * len(log.input_names)
    applied = log.layout.applied
    per_input = {name: control_metrics(t, log[f"{name}_applied"] if applied else log[name], actuator,
                                       chatter_frequency, log[name] if applied else None)
                 for name, actuator in zip(log.input_names, actuators, strict=True)}
    if len(per_input) == 1:
        control = next(iter(per_input.values()))
    else:
        control = {name: _combined(metric.combine, [m[name] for m in per_input.values() if name in m])
                   for name, metric in metrics_of("control") if any(name in m for m in per_input.values())}
        control.update(per_input)
    return {"outputs": outputs, "control": control}


def _combined(how: str, values: list):
    """The inputs' values of one control metric added up (``sum``) or the largest (``max``), over those that
    exist (a metric may be ``None`` for one input); ``None`` when none does."""
    present = [v for v in values if v is not None]
    if not present:
        return None
    return sum(present) if how == "sum" else max(present)


# The built-in metrics, in the order of metrics.json; `row`/`rank` give compare's table, `column` the CLI's.
register_metric("iae", lambda t, e, c: iae(t, e), label="IAE", column="IAE", row="IAE", rank=4)
register_metric("itae", lambda t, e, c: itae(t, e), label="ITAE", column="ITAE", row="ITAE", rank=5)
register_metric("ise", lambda t, e, c: ise(t, e), label="ISE", column="ISE")
register_metric("rmse", lambda t, e, c: rmse(e), label="RMSE", column="RMSE", row="RMSE", rank=6)
register_metric("settling_time", lambda t, e, c: settling_time(t, e, c.band), label="settling time",
                column="settling [s]", row="settling time [s]", rank=1, missing="not settled")
register_metric("overshoot", lambda t, e, c: overshoot(e), label="overshoot", column="overshoot [%]",
                row="overshoot [%]", rank=2)
register_metric("late_max_error", lambda t, e, c: late_max_abs(t, e, c.late_window), label="max |e|, last window",
                row="max |e|, last window", rank=3)
register_metric("isv", lambda t, u, c: isv(t, u), kind="control", label="ISV", row="ISV = int u^2 dt", rank=2,
                input_row="{input}: ISV = int {input}^2 dt")
register_metric("max_abs", lambda t, u, c: max_abs(u), kind="control", label="max |u|", row="max |u|", rank=1,
                combine="max")
register_metric("chattering", lambda t, u, c: chattering(t, u), kind="control", label="chattering",
                row="chattering [per s]", rank=3, unit="per s")
register_metric("total_variation_rate", lambda t, u, c: chattering(t, u), kind="control",
                label="total variation per second", unit="per s")
register_metric("high_frequency_fraction", lambda t, u, c: high_frequency_fraction(t, u, c.chatter_frequency),
                kind="control", label="power above the chatter frequency", combine="max")
register_metric("saturated_fraction", lambda t, u, c: saturated_fraction(u if c.commanded is None else c.commanded,
                                                                         c.actuator), kind="control",
                label="in saturation", row="in saturation (fraction of periods)", rank=4, combine="max",
                input_row="{input}: in saturation (fraction of periods)", limited=True)
register_metric("max_applied", lambda t, u, c: max_applied(u, c.actuator), kind="control", label="max |applied|",
                row="max |applied force|", rank=5, combine="max", input_row="{input}: max |applied force|",
                limited=True)
