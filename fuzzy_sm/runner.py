"""Run a scenario and write its outputs: metrics, trajectory, plot and video.

Outputs land in one folder (default ``runs/<name>/``): ``metrics.json``,
``trajectory.csv``, ``plot.png``, ``phase.png``, ``video.mp4``, ``scenario.yaml`` (the
exact scenario text that produced them), ``log.npz`` (the log, exactly) and, written
last, ``run.json`` (what the results depend on: see :mod:`fuzzy_sm.provenance`). They are written from whatever the run
recorded, so a diverged run still leaves its partial trajectory, plot and video.
The cheap, most valuable files are written first.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import metrics as metrics_module
from .provenance import code_version, fingerprint, read_stamp
from .scenario import LoadedScenario, Setup, build
from .sim.loop import Log, RunResult


@dataclass
class RunOutputs:
    setup: Setup
    result: RunResult
    metrics: dict
    out_dir: Path
    files: dict[str, Path] = field(default_factory=dict)
    video_frames: int = 0
    video_backend: str | None = None
    video_error: str | None = None


def _json_safe(value):
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def metrics_document(setup: Setup, result: RunResult) -> dict:
    plant, options = setup.plant, setup.scenario.config.metrics
    computed = metrics_module.compute(result.log, plant.output_names, plant.reference_names, setup.settling_band,
                                      options.late_window)
    if len(result.log):
        computed["controller"] = setup.controller.run_metrics(result.log, tuple(options.transition_bands),
                                                              options.late_window)
    return _json_safe({
        "scenario": setup.scenario.name,
        "seed": setup.scenario.config.seed,
        "status": result.status,
        "diverged_at": result.diverged_at,
        "message": result.message,
        "simulated_time": round(len(result.log) * setup.loop.control_period, 9),
        "settling_band": setup.settling_band,
        **computed,
    })


def write_trajectory(result: RunResult, path: Path) -> Path:
    names, values = result.log.columns()
    np.savetxt(path, values, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    return path


def stamp(setup: Setup, seed: int | None = None) -> dict:
    """What ``run.json`` records: the run's fingerprint and the code version (see :mod:`fuzzy_sm.provenance`)."""
    cfg = setup.scenario.config
    seed = cfg.seed if seed is None else seed
    return {"scenario": cfg.name, "seed": seed, "code_version": code_version(),
            "fingerprint": fingerprint(setup.scenario.text, seed, list(setup.dependencies))}


def finished(setup: Setup, out_dir: Path, video: bool, seed: int | None = None) -> tuple[dict, Log] | None:
    """``(metrics, log)`` of a finished run of exactly this scenario, seed and code in ``out_dir``, or ``None``."""
    out_dir = Path(out_dir)
    recorded = read_stamp(out_dir)
    wanted = stamp(setup, seed)
    if recorded is None or any(recorded.get(k) != v for k, v in wanted.items()):
        return None
    if video and setup.scenario.config.outputs.video.enabled and not recorded.get("video"):
        return None
    try:
        return json.loads((out_dir / "metrics.json").read_text()), Log.load(out_dir / "log.npz")
    except (OSError, ValueError, KeyError):
        return None


def run(loaded: LoadedScenario, out_dir: Path | None = None, *, video: bool = True,
        progress: Callable[[float], None] | None = None,
        on_stage: Callable[[str], None] | None = None) -> RunOutputs:
    """Build, simulate and write every output of one scenario."""
    setup = build(loaded)
    out_dir = Path(out_dir) if out_dir is not None else Path("runs") / loaded.name
    out_dir.mkdir(parents=True, exist_ok=True)
    result = setup.loop.run(progress)
    document = metrics_document(setup, result)
    outputs = RunOutputs(setup, result, document, out_dir)

    (out_dir / "scenario.yaml").write_text(loaded.text)
    outputs.files["metrics"] = out_dir / "metrics.json"
    outputs.files["metrics"].write_text(json.dumps(document, indent=2) + "\n")
    options = loaded.config.outputs
    if options.csv:
        outputs.files["trajectory"] = write_trajectory(result, out_dir / "trajectory.csv")
    if options.plot and len(result.log):
        from .plots import plot_phase, plot_run

        if on_stage:
            on_stage("plot")
        title = f"{loaded.name}: {setup.controller.title}"
        outputs.files["plot"] = plot_run(result, setup.plant, setup.controller, out_dir / "plot.png", title)
        outputs.files["phase"] = plot_phase(result, setup.plant, out_dir / "phase.png", loaded.name)
    if video and options.video.enabled and len(result.log):
        from .render import render_video_anywhere

        if on_stage:
            on_stage("video")
        cfg = options.video
        path = out_dir / "video.mp4"
        try:
            outputs.video_frames, outputs.video_backend = render_video_anywhere(
                setup.model, result.log.t, result.log.qpos, path, fps=cfg.fps, width=cfg.width,
                height=cfg.height, camera=setup.camera)
            outputs.files["video"] = path
        except RuntimeError as err:
            outputs.video_error = str(err)
    # The log (exact, for reuse by `fuzzy-sm compare`) and, last, the stamp that marks the folder finished.
    result.log.save(out_dir / "log.npz")
    (out_dir / "run.json").write_text(json.dumps({**stamp(setup), "video": "video" in outputs.files,
                                                  "status": result.status}, indent=2) + "\n")
    return outputs
