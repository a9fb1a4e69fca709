"""Run a scenario and write its outputs: metrics, trajectory, plot and video.

Outputs land in one folder (default ``runs/<name>/``): ``scenario.yaml`` (the exact
scenario text, written first: it says whose folder this is), ``metrics.json``,
``trajectory.csv`` (every k-th logged sample, at ``outputs.csv.rate``: docs/outputs.md,
"Outputs"), ``plot.png``, ``phase.png``, ``video.mp4``, ``log.npz`` (the log, exactly,
at the control rate; the metrics are computed from it) and, written last,
``run.json`` (what the results depend on: see :mod:`fuzzy_sm.provenance`). A folder
without ``run.json`` is visibly incomplete.

The folder tells the truth (docs/reliability.md):

* it is checked before anything is simulated: writable, and not holding another
  scenario's run (refused unless ``force``, which clears that run's files first);
  files of an earlier run of the same scenario are removed, never left beside new ones;
* every file is written to a temporary name and renamed into place;
* the log streams to disk during the run (:mod:`fuzzy_sm.log`) and every output
  is written from it block by block or a column at a time, so memory stays flat
  in the run's duration;
* a run that diverges, leaves its model's domain or is interrupted (Ctrl-C) still
  writes what it recorded, with its ``status`` in ``metrics.json`` and ``run.json``
  (an interrupted run skips the plot and the video);
* a machine fault while writing (full disk) is a one-line
  :class:`~fuzzy_sm.errors.MachineError`, and the folder is left without ``run.json``.
"""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from . import metrics as metrics_module
from . import yaml_input
from .errors import InputError, Interrupted, MachineError, NoRendererError, VideoError
from .files import PARTIAL_PREFIX, atomic_path, free_bytes, remove, writable_folder, write_text
from .locks import folder_lock
from .log import LogFile, RunResult
from .plants.actuators import actuators_of
from .provenance import code_version, fingerprint, read_stamp, versions
from .sim.actuation import with_scenario_actuator
from .scenario import LoadedScenario, Setup, build

#: Every file a run writes, in the order it writes them.
RUN_FILES = ("scenario.yaml", "metrics.json", "trajectory.csv", "plot.png", "phase.png", "video.mp4", "log.npz",
             "run.json")
#: Where the log streams to during a run (removed once ``log.npz`` is written).
LOG_FOLDER = PARTIAL_PREFIX + "log"
#: Bytes of ``trajectory.csv`` per value (``%.10g`` and a separator), for the disk estimate.
CSV_BYTES_PER_VALUE = 18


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
    #: No OpenGL backend renders on this machine (then ``video_error`` says why): not a failure of the run.
    no_renderer: bool = False
    #: The stages after the physics that failed (``trajectory``, ``plot``, ``phase``, ``video``): one line each.
    failed_stages: dict[str, str] = field(default_factory=dict)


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
    actuators = input_actuators(setup)
    with np.errstate(all="ignore"):  # a diverging run's huge values give inf metrics, written as null
        computed = metrics_module.compute(result.log, plant.output_names, plant.reference_names,
                                          setup.settling_band, options.late_window, actuators,
                                          options.chatter_frequency)
        if len(result.log):
            computed["controller"] = setup.controller.run_metrics(result.log, tuple(options.transition_bands),
                                                                  options.late_window)
    return _json_safe({
        "scenario": setup.scenario.name,
        "seed": setup.scenario.config.seed,
        "status": result.status,
        "diverged_at": result.diverged_at,
        "stopped_at": result.stopped_at,
        "message": result.message,
        "simulated_time": round(len(result.log) * setup.loop.control_period, 9),
        "settling_band": setup.settling_band,
        **({"model": setup.model_origin.as_dict()} if setup.model_origin is not None else {}),
        # The limits MuJoCo clamps the inputs with, where it clamps any (docs/metrics.md §3.1).
        **({"actuators": {name: a.ranges() for name, a in zip(plant.input_names, actuators, strict=True)}}
           if actuators and any(a.limited for a in actuators) else {}),
        # With an actuators: section the control metrics read the applied force (docs/bench.md).
        **({"control_signal": "u_applied"} if result.log.layout.applied else {}),
        **computed,
    })


def input_actuators(setup: Setup):
    """The actuators of the plant's inputs, in order (:func:`~fuzzy_sm.plants.actuators.actuators_of`), or
    ``None`` where the inputs are not the model's motors one for one (the continuum robot's wrenches)."""
    found = actuators_of(setup.model)
    wrenched = getattr(setup.plant, "inputs_as_wrenches", False)
    found = found if found is not None and len(found) == setup.plant.n_inputs and not wrenched else None
    return with_scenario_actuator(found, setup.loop.actuation, setup.plant.input_names)


def saturation_note(metrics: dict, input_names) -> str | None:
    """One line for the run's summary when an input spent control periods in saturation, else ``None``."""
    control = metrics.get("control", {})
    inputs = {name: control[name] for name in input_names} if len(input_names) > 1 else {input_names[0]: control}
    applied_only = metrics.get("control_signal") == "u_applied"  # max_abs is then the applied force's too
    said = [f"{name} in {m['saturated_fraction']:.1%} of the periods (" + (
            f"max applied |u| {m['max_applied']:.4g})" if applied_only else
            f"max commanded |u| {m['max_abs']:.4g}, applied {m['max_applied']:.4g})")
            for name, m in inputs.items() if (m.get("saturated_fraction") or 0) > 0 and m.get("max_abs") is not None]
    return f"actuator saturation: {'; '.join(said)}" if said else None


def engine_text(engine: dict | None) -> str:
    """The path a run took, for a terminal: ``compiled``, or ``interpreted: <reason>``."""
    if not engine or engine.get("path") is None:
        return "engine path not recorded"
    return engine["path"] + (f": {engine['reason']}" if engine.get("reason") else "")


def write_trajectory(result: RunResult, path: Path, every: int = 1) -> Path:
    """``trajectory.csv``: every ``every``-th row of the log's trajectory table (docs/outputs.md, "Outputs").

    Written block by block and renamed into place; the first row is the first sample.
    """
    log = result.log
    with atomic_path(path) as temporary, open(temporary, "w") as stream:
        stream.write(",".join(log.layout.trajectory_names()) + "\n")
        for block in log.iter_trajectory(every=every):
            np.savetxt(stream, block, delimiter=",", fmt="%.10g")
    return path


def stamp(setup: Setup, seed: int | None = None) -> dict:
    """What ``run.json`` records: the run's fingerprint and the code version (see :mod:`fuzzy_sm.provenance`)."""
    cfg = setup.scenario.config
    seed = cfg.seed if seed is None else seed
    return {"scenario": cfg.name, "seed": seed, "code_version": code_version(),
            "fingerprint": fingerprint(setup.scenario.text, seed, list(setup.dependencies))}


def finished(setup: Setup, out_dir: Path, video: bool, seed: int | None = None) -> tuple[dict, LogFile] | None:
    """``(metrics, log)`` of a finished run of exactly this scenario, seed and code in ``out_dir``, or ``None``.

    An interrupted run, or a folder whose ``metrics.json`` or ``log.npz`` is missing,
    truncated or corrupt, is not finished (it is never an error: the run is redone).
    """
    out_dir = Path(out_dir)
    recorded = read_stamp(out_dir)
    wanted = stamp(setup, seed)
    if recorded is None or any(recorded.get(k) != v for k, v in wanted.items()):
        return None
    if recorded.get("status") == "interrupted":
        return None
    if video and setup.scenario.config.outputs.video.enabled and not recorded.get("video"):
        return None
    try:
        metrics = json.loads((out_dir / "metrics.json").read_text())
        log = LogFile.open(out_dir / "log.npz")
        log.verify()
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error):
        return None
    if not isinstance(metrics, dict) or metrics.get("status") != recorded.get("status"):
        return None
    return metrics, log


def folder_owner(out_dir: Path) -> str | None:
    """The scenario whose run a folder holds: from ``run.json``, ``metrics.json`` or ``scenario.yaml``."""
    stamp_ = read_stamp(out_dir) or {}
    if isinstance(stamp_.get("scenario"), str):
        return stamp_["scenario"]
    for name, read in (("metrics.json", json.loads), ("scenario.yaml", yaml_input.safe_load)):
        try:
            document = read((out_dir / name).read_text())
        except (OSError, ValueError, RecursionError, yaml.YAMLError):
            continue
        key = "scenario" if name == "metrics.json" else "name"
        if isinstance(document, dict) and isinstance(document.get(key), str):
            return document[key]
    return None


def prepare_folder(out_dir: Path, name: str, force: bool = False) -> Path:
    """Make ``out_dir`` ready for a run of scenario ``name`` (see the module docstring).

    Raises :class:`~fuzzy_sm.errors.MachineError` when it cannot be written and
    :class:`~fuzzy_sm.errors.InputError` when it holds another scenario's run and
    ``force`` is false. Only this project's run files are ever removed.
    """
    out_dir = writable_folder(out_dir)
    ours = sorted(p for p in out_dir.iterdir() if p.name in RUN_FILES or p.name.startswith(PARTIAL_PREFIX))
    owner = folder_owner(out_dir)
    if ours and owner != name and not force:
        whose = f"a run of scenario {owner!r}" if owner else "files of a run that cannot be identified"
        raise InputError(f"{out_dir}: holds {whose}; choose another --out, or pass --force to replace it")
    remove(ours)
    return out_dir


def check_disk(setup: Setup, out_dir: Path) -> None:
    """Refuse a run whose log and trajectory will not fit on ``out_dir``'s disk (before it starts)."""
    loop, every = setup.loop, setup.csv_every
    layout = loop.layout()
    needed = 2 * layout.row_bytes() * loop.n_control  # the streamed log, then log.npz at worst uncompressed
    if every is not None:  # the CSV's rows: samples 0, every, 2 every, ...
        needed += CSV_BYTES_PER_VALUE * len(layout.trajectory_names()) * -(-loop.n_control // every)
    free = free_bytes(out_dir)
    if free is not None and needed > free:
        raise MachineError(f"{out_dir}: the run needs about {_size(needed)} of disk for its log"
                           f"{' and trajectory.csv' if every is not None else ''}, and {_size(free)} is free; "
                           "shorten simulation.duration, lengthen simulation.control_period or set outputs.csv: false")


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} TB"


def start_folder(setup: Setup, out_dir: Path | None = None, force: bool = False) -> Path:
    """Check ``out_dir`` (default ``runs/<name>/``) and the disk, and write ``scenario.yaml`` into it.

    What :func:`run` does before simulating, and what :func:`write_outputs` expects
    to have been done. Raises :class:`~fuzzy_sm.errors.MachineError` (cannot write,
    too little disk) and :class:`~fuzzy_sm.errors.InputError` (another scenario's run).
    """
    name = setup.scenario.name
    out_dir = prepare_folder(Path(out_dir) if out_dir is not None else Path("runs") / name, name, force)
    check_disk(setup, out_dir)
    write_text(out_dir / "scenario.yaml", setup.scenario.text)
    return out_dir


def run(loaded: LoadedScenario, out_dir: Path | None = None, *, video: bool = True,
        progress: Callable[[float], None] | None = None,
        on_stage: Callable[[str], None] | None = None, force: bool = False, setup: Setup | None = None,
        on_frame: Callable[[int, int], None] | None = None) -> RunOutputs:
    """Build, simulate and write every output of one scenario (see the module docstring).

    ``setup``: the scenario already built (and changed: a controller made in Python,
    :func:`fuzzy_sm.scenario.python_controller.with_controller`); ``loaded`` is then its scenario.

    The folder is checked and the disk estimated before the simulation starts. A
    Ctrl-C during the simulation ends it as ``status: interrupted`` with its partial
    outputs written; one while writing them removes the file in progress, keeps the
    others and raises :class:`~fuzzy_sm.errors.Interrupted`.

    ``on_stage(name)`` is told as each phase begins (``simulating``, then those of :func:`write_outputs`),
    ``on_frame(done, total)`` as each video frame is drawn (``fuzzy_sm.cli.run_progress``).
    """
    setup = build(loaded) if setup is None else setup
    if video and loaded.config.outputs.video.enabled:
        from .render import video_workers

        video_workers()  # a bad FUZZY_SM_VIDEO_WORKERS fails before the simulation, not after it
    out_dir = Path(out_dir) if out_dir is not None else Path("runs") / setup.scenario.name
    with folder_lock(out_dir, "fuzzy-sm run " + setup.scenario.name):  # one writer per folder (fuzzy_sm.locks)
        out_dir = start_folder(setup, out_dir, force)
        log_folder = out_dir / LOG_FOLDER
        try:
            if on_stage:
                on_stage("simulating")
            result = setup.loop.run(progress, log_folder=log_folder)
            return write_outputs(setup, result, out_dir, video=video, on_stage=on_stage, on_frame=on_frame)
        except OSError as err:  # the streamed log could not be written
            raise MachineError.from_os_error(err, log_folder, "cannot write the log") from None
        finally:
            remove([log_folder])


def write_outputs(setup: Setup, result: RunResult, out_dir: Path, *, video: bool = True,
                  on_stage: Callable[[str], None] | None = None, metrics: dict | None = None,
                  on_frame: Callable[[int, int], None] | None = None) -> RunOutputs:
    """Write every output of a simulated run into a folder made ready by :func:`start_folder`.

    ``metrics`` is :func:`metrics_document` of the run when the caller has it. A
    streamed log is replaced in ``result`` by the written ``log.npz`` (its raw files
    are about to go); a log in memory stays. A video that cannot be made is noted in
    ``video_error`` and the other outputs are still written. Ctrl-C while writing
    raises :class:`~fuzzy_sm.errors.Interrupted`, leaving the folder without ``run.json``.
    ``on_stage`` is told ``metrics``, ``trajectory``, ``plot``, ``video`` and ``writing`` as each begins.
    """
    if on_stage and metrics is None:
        on_stage("metrics")
    outputs = RunOutputs(setup, result, metrics if metrics is not None else metrics_document(setup, result), out_dir)
    outputs.files["scenario"] = out_dir / "scenario.yaml"
    try:
        _write_outputs(outputs, video and result.status != "interrupted", on_stage, on_frame)
    except KeyboardInterrupt:
        raise Interrupted(f"{out_dir}: interrupted while writing the outputs; the folder has no run.json "
                          "(incomplete): run the same command again") from None
    return outputs


def _write_outputs(outputs: RunOutputs, video: bool, on_stage: Callable[[str], None] | None,
                   on_frame: Callable[[int, int], None] | None = None) -> None:
    """Every output after the simulation, cheap and valuable first; ``run.json`` last.

    The trajectory, the plots and the video are each a stage of their own (:func:`_stage`):
    one that fails is named in ``failed_stages`` and in ``run.json``, and the others are still written.
    """
    setup, result, out_dir = outputs.setup, outputs.result, outputs.out_dir
    loaded, options = setup.scenario, setup.scenario.config.outputs
    outputs.files["metrics"] = write_text(out_dir / "metrics.json", json.dumps(outputs.metrics, indent=2) + "\n")
    if setup.csv_every is not None:
        if on_stage:
            on_stage("trajectory")
        _stage(outputs, "trajectory", lambda: write_trajectory(result, out_dir / "trajectory.csv", setup.csv_every))
    if options.plot and len(result.log) and result.status != "interrupted":
        from .plots import plot_phase, plot_run

        if on_stage:
            on_stage("plot")
        title = f"{loaded.name}: {setup.controller.title}"
        _stage(outputs, "plot", lambda: _plotted(out_dir / "plot.png", plot_run, result, setup.plant,
                                                 setup.controller, title=title))
        _stage(outputs, "phase", lambda: _plotted(out_dir / "phase.png", plot_phase, result, setup.plant,
                                                  title=loaded.name))
    if video and options.video.enabled and len(result.log):
        with mujoco_warnings(result.warnings):  # rendering computes poses: MuJoCo may warn of them too
            _stage(outputs, "video", lambda: _write_video(outputs, on_stage, on_frame))
    # The log (exact, for reuse by `fuzzy-sm compare`) and, last, the stamp that marks the folder finished.
    if on_stage:
        on_stage("writing")
    with atomic_path(out_dir / "log.npz") as temporary:
        result.log.save(temporary)
    if isinstance(result.log, LogFile) and result.log.folder is not None:
        result.log = LogFile.open(out_dir / "log.npz")  # the streamed files are about to go
    outputs.files["log"] = out_dir / "log.npz"
    origin = {"model": setup.model_origin.as_dict()} if setup.model_origin is not None else {}
    if result.engine is not None:  # which form of the loop ran it (docs/engine.md, "Which path a run took"); not
        origin["engine"] = result.engine  # in the stamp: both give the same results, and older run.json files vouch
    failed = {"failed_stages": outputs.failed_stages} if outputs.failed_stages else {}
    warned = {"mujoco_warnings": result.warnings} if getattr(result, "warnings", None) else {}
    write_text(out_dir / "run.json", json.dumps({**stamp(setup), "video": "video" in outputs.files,
                                                 "status": result.status, **origin, **failed, **warned,
                                                 "versions": versions()}, indent=2) + "\n")


#: What a stage's file is called in ``RunOutputs.files``, by stage.
_STAGE_FILES = {"trajectory": "trajectory", "plot": "plot", "phase": "phase"}


def _stage(outputs: RunOutputs, name: str, write: Callable[[], Path | None]) -> None:
    """Run one output stage; a failure other than a machine fault (a full disk stays one) or Ctrl-C is noted
    in ``failed_stages`` as one line, its file is not left half written (:func:`~fuzzy_sm.files.atomic_path`),
    and the run's other outputs go on (docs/reliability.md, "Output folders that tell the truth")."""
    try:
        with np.errstate(all="ignore"):  # a diverged run's huge values are drawn or refused, not warned about
            path = write()
    except MachineError:
        raise
    except Exception as err:  # noqa: BLE001 (any failure of a stage after the physics must not lose the run)
        text = " ".join(f"{type(err).__name__}: {err}".split())
        outputs.failed_stages[name] = text if len(text) <= 200 else text[:200] + "..."
        return
    if name in _STAGE_FILES and path is not None:
        outputs.files[_STAGE_FILES[name]] = path


@contextmanager
def mujoco_warnings(into: list[str]) -> Iterator[None]:
    """MuJoCo's warnings during the block appended to ``into`` (each once), instead of printed and written to a
    ``MUJOCO_LOG.TXT`` in the working directory, which is what MuJoCo does without a handler."""
    import mujoco

    def keep(text: str) -> None:
        text = " ".join(text.split())
        if text not in into:
            into.append(text)

    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(keep)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


def _plotted(path: Path, draw, *arguments, title: str) -> Path:
    with atomic_path(path) as temporary:
        draw(*arguments, temporary, title)
    return path


def _write_video(outputs: RunOutputs, on_stage: Callable[[str], None] | None,
                 on_frame: Callable[[int, int], None] | None = None) -> None:
    from .render import render_video_anywhere

    if on_stage:
        on_stage("video")
    setup, log, cfg = outputs.setup, outputs.result.log, outputs.setup.scenario.config.outputs.video
    path = outputs.out_dir / "video.mp4"
    try:
        with atomic_path(path) as temporary:
            outputs.video_frames, outputs.video_backend = render_video_anywhere(
                setup.model, log.t, log.qpos, temporary, fps=cfg.fps, width=cfg.width, height=cfg.height,
                camera=setup.camera, quality=cfg.quality, on_frame=on_frame)
        outputs.files["video"] = path
    except VideoError as err:
        outputs.video_error, outputs.no_renderer = str(err), isinstance(err, NoRendererError)
