"""Noise levels measured on another scenario's run (``rms_of``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .building import build
from .errors import ScenarioError, _shown
from .loading import load_scenario
from .schema import RmsOf

_RMS_CACHE: dict[tuple, float] = {}
_RMS_ACTIVE: set[Path] = set()


def reference_rms(file: Path, spec: "RmsOf", where: str) -> float:
    """``fraction * RMS`` of a logged signal over the whole run of another scenario.

    Seed 004 sizes its noise load as 40 % of the input amplitude of the undisturbed
    controller; the amplitude is measured here, never typed. Runs are cached per
    process (by file contents and signal).
    """
    try:
        path = (file.parent / spec.scenario).resolve()
        found = path.is_file()
    except (OSError, RuntimeError) as err:  # a name too long to look up, a symlink loop
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        raise ScenarioError(file, f"{where}.scenario", f"cannot look up {_shown(spec.scenario)}: {reason}") from None
    if not found:
        raise ScenarioError(file, f"{where}.scenario", f"file not found: {_shown(spec.scenario, quote=False)}")
    if path in _RMS_ACTIVE:
        raise ScenarioError(file, f"{where}.scenario", "a scenario cannot take its noise level from itself")
    key = (path, path.read_bytes(), spec.signal)
    if key not in _RMS_CACHE:
        _RMS_ACTIVE.add(path)
        try:
            result = build(load_scenario(path)).loop.run()
        finally:
            _RMS_ACTIVE.discard(path)
        if spec.signal not in result.log:
            raise ScenarioError(file, f"{where}.signal", f"{spec.scenario} logs no signal {spec.signal!r}")
        if result.diverged:
            raise ScenarioError(file, f"{where}.scenario", f"the reference run diverged: {result.message}")
        _RMS_CACHE[key] = float(np.sqrt(np.mean(np.square(result.log[spec.signal]))))
    return spec.fraction * _RMS_CACHE[key]

