"""Noise levels measured on other scenarios' runs (``rms_of``), as a step before the build.

:func:`measure_levels` finds every ``rms_of`` of a scenario, runs the scenarios they
name and returns the levels by field; :func:`~fuzzy_sm.scenario.build` takes them
(and measures them itself when it is not given them).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydantic import BaseModel

from .errors import ScenarioError, _shown
from .loading import LoadedScenario, load_scenario
from .signals import RmsOf


def rms_references(config: BaseModel) -> dict[str, RmsOf]:
    """Every ``rms_of`` of a scenario, by its field (``disturbances[0].torque.j1.rms_of``), in file order.

    Walks the validated models (of any registered kind) without recursion, each node once.
    """
    found: dict[str, RmsOf] = {}
    stack, seen = [(config, "")], set()
    while stack:
        node, where = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, RmsOf):
            found[where] = node
            continue
        if isinstance(node, BaseModel):
            items = [(name, getattr(node, name)) for name in type(node).model_fields]
        elif isinstance(node, dict):
            items = [(str(key), value) for key, value in node.items()]
        elif isinstance(node, (list, tuple)):
            items = [(f"[{i}]", value) for i, value in enumerate(node)]
        else:
            continue
        children = [(value, where + key if key.startswith("[") else (where + "." if where else "") + key)
                    for key, value in items if isinstance(value, (BaseModel, dict, list, tuple))]
        stack.extend(reversed(children))
    return found


def measure_levels(loaded: LoadedScenario, run: Callable) -> dict[str, float]:
    """The level of every ``rms_of`` of ``loaded``, by its field; ``run(loaded)`` runs a named scenario."""
    return {where: reference_rms(loaded.path, spec, where, run)
            for where, spec in rms_references(loaded.config).items()}

_RMS_CACHE: dict[tuple, float] = {}
_RMS_ACTIVE: set[Path] = set()
_LAST_RUN: dict = {}  # {"key": (path, contents, run), "result": RunResult}: see _reference_run


def reference_rms(file: Path, spec: RmsOf, where: str, run: Callable | None = None) -> float:
    """``fraction * RMS`` of a logged signal over the whole run of another scenario
    (``about: final``: of the signal less its last value).

    Paper 004 sizes its noise load as 40 % of the input amplitude of the undisturbed
    controller; the amplitude is measured here, never typed. Runs are cached per
    process (by file contents and signal). ``run(loaded)`` runs the named scenario
    (default: build and run it).
    """
    try:
        path = (file.parent / spec.scenario).resolve()
        found = path.is_file()
    except (OSError, RuntimeError, ValueError) as err:  # a name too long to look up, a symlink loop, a NUL
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        raise ScenarioError(file, f"{where}.scenario", f"cannot look up {_shown(spec.scenario)}: {reason}") from None
    if not found:
        raise ScenarioError(file, f"{where}.scenario", f"file not found: {_shown(spec.scenario, quote=False)}")
    if path in _RMS_ACTIVE:
        raise ScenarioError(file, f"{where}.scenario", "a scenario cannot take its noise level from itself")
    contents = path.read_bytes()
    key = (path, contents, spec.signal, spec.about)
    if key not in _RMS_CACHE:
        result = _reference_run(path, contents, run)
        if spec.signal not in result.log:
            raise ScenarioError(file, f"{where}.signal", f"{spec.scenario} logs no signal {spec.signal!r}")
        if result.diverged:
            raise ScenarioError(file, f"{where}.scenario", f"the reference run diverged: {result.message}")
        signal = np.asarray(result.log[spec.signal])
        if spec.about == "final":
            signal = signal - signal[-1]
        _RMS_CACHE[key] = float(np.sqrt(np.mean(np.square(signal))))
    return spec.fraction * _RMS_CACHE[key]


def _reference_run(path: Path, contents: bytes, run):
    """The run of the reference scenario at ``path``; the latest is kept, because a scenario
    usually takes several levels from the same one (paper 004's six actuator forces): one
    run serves them all, and only one log is held."""
    key = (path, contents, run)
    if _LAST_RUN.get("key") != key:
        _RMS_ACTIVE.add(path)
        try:
            result = (run or _build_and_run)(load_scenario(path))
        finally:
            _RMS_ACTIVE.discard(path)
        _LAST_RUN.clear()
        _LAST_RUN.update(key=key, result=result)
    return _LAST_RUN["result"]


def _build_and_run(loaded: LoadedScenario):
    from .building import build  # building measures levels with this module: the import is one way at load time

    return build(loaded).loop.run()
