"""Performance metrics of a run, computed from the control-rate log.

Integrals use the trapezoidal rule over the logged samples. Per tracked output,
with the tracking error ``e = x - r``:

* ``iae = int |e| dt``, ``itae = int t |e| dt``, ``ise = int e^2 dt``,
  ``rmse = sqrt(mean(e^2))`` (over the samples);
* ``settling_time``: the last time ``|e|`` exceeds the band (spec cartpole.md §7,
  "ts(|z| < tol)"); ``0`` if it never does, ``None`` if it still does at the
  last sample (not settled);
* ``overshoot``: how far the error goes past zero on the opposite side of its
  initial value, in % of ``|e(0)|``. For a set-point step this is the classical
  overshoot; ``None`` when ``e(0) = 0``;
* ``late_max_error``: ``max |e|`` over the last ``late_window`` seconds (10 s by
  default): the residual error once transients are over.

For the control ``u``: ``isv = int u^2 dt`` (integral of squared value, seed 002's
Table 1), ``max_abs``, and ``chattering``, the total variation ``sum |du|`` per
second of run.
"""

from __future__ import annotations

import math

import numpy as np

from .log import Log


def _trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    if len(t) < 2:
        return 0.0
    return float(np.trapezoid(y, t))


def iae(t, e) -> float:
    return _trapezoid(np.abs(e), t)


def itae(t, e) -> float:
    return _trapezoid(t * np.abs(e), t)


def ise(t, e) -> float:
    return _trapezoid(np.square(e), t)


def rmse(e) -> float:
    return float(np.sqrt(np.mean(np.square(e)))) if len(e) else math.nan


def settling_time(t, e, band: float) -> float | None:
    """Last time ``|e| > band``; 0 if never, ``None`` if still outside at the end."""
    outside = np.flatnonzero(np.abs(e) > band)
    if outside.size == 0:
        return 0.0
    if outside[-1] == len(e) - 1:
        return None
    return float(t[outside[-1]])


def overshoot(e) -> float | None:
    """Peak excursion of ``e`` beyond zero, opposite to ``e(0)``, in % of ``|e(0)|``."""
    if len(e) == 0 or e[0] == 0:
        return None
    opposite = -np.sign(e[0]) * np.asarray(e)
    return float(max(0.0, opposite.max()) / abs(e[0]) * 100.0)


def control_metrics(t, u) -> dict:
    """ISV, peak and chattering of one input signal."""
    duration = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    variation = float(np.abs(np.diff(u)).sum()) if len(u) > 1 else 0.0
    return {
        "isv": _trapezoid(np.square(u), t),
        "max_abs": float(np.abs(u).max()) if len(u) else math.nan,
        "chattering": variation / duration if duration > 0 else 0.0,
    }


def late_max_abs(t, e, window: float) -> float | None:
    """``max |e|`` over the last ``window`` seconds of the log."""
    if len(t) == 0:
        return None
    return float(np.abs(np.asarray(e)[t >= t[-1] - window]).max())


def output_metrics(t, e, band: float, late_window: float = 10.0) -> dict:
    return {
        "iae": iae(t, e),
        "itae": itae(t, e),
        "ise": ise(t, e),
        "rmse": rmse(e),
        "settling_time": settling_time(t, e, band),
        "overshoot": overshoot(e),
        "late_max_error": late_max_abs(t, e, late_window),
    }


def compute(log: Log, output_names, reference_names, settling_band: dict[str, float], late_window: float = 10.0) -> dict:
    """``{"outputs": {name: {...}}, "control": {...}}`` for a log (see module docstring).

    With several inputs, ``control`` holds the totals (ISV summed, peak and
    chattering over all inputs) and one entry per input.
    """
    t = log.t
    outputs = {}
    for output, ref in zip(output_names, reference_names):
        outputs[output] = output_metrics(t, log[output] - log[ref], settling_band[output], late_window)
    per_input = {name: control_metrics(t, log.u[:, i]) for i, name in enumerate(log.input_names)}
    if len(per_input) == 1:
        control = next(iter(per_input.values()))
    else:
        control = {
            "isv": sum(m["isv"] for m in per_input.values()),
            "max_abs": max(m["max_abs"] for m in per_input.values()),
            "chattering": sum(m["chattering"] for m in per_input.values()),
            **per_input,
        }
    return {"outputs": outputs, "control": control}
