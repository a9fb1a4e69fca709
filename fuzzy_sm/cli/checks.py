"""``fuzzy-sm validate`` and ``fuzzy-sm doctor``: is the physics right, and does this machine render?"""

from __future__ import annotations

import os
import sys

from .._gl import chosen_by_user
from ..errors import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK
from .common import _console


def model_reference(text: str):
    """A command line's model: ``PACKAGE:NAME`` (a package of :data:`~fuzzy_sm.plants.sources.PACKAGES`)
    is the scenario form ``{PACKAGE: NAME}`` (docs/scenarios.md); anything else a bundled name or a path."""
    from ..plants.sources import PACKAGES

    package, colon, name = text.partition(":")
    return {package: name} if colon and package in PACKAGES and name else text


def command_validate(args) -> int:
    import mujoco
    from rich.table import Table

    from ..plants import ModelNotFoundError, ModelStructureError, load
    from ..plants.validation import cross_check

    try:
        model, plant, path = load(model_reference(args.model))
    except ModelNotFoundError as err:
        print(f"{args.model}: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as err:
        kind = "structure" if isinstance(err, ModelStructureError) else "MuJoCo"
        print(f"{args.model}: {kind}: {' '.join(str(err).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
    checks = cross_check(model, plant, samples=args.samples, seed=args.seed)
    if hasattr(plant, "describe"):  # a plant identified by structure says what it found (docs/models/families.md)
        _console().print(plant.describe(), soft_wrap=True, markup=False)
    table = Table(title=f"{path.name}: analytic {type(plant).__name__} vs MuJoCo {mujoco.__version__}, "
                        f"{args.samples} random states", title_justify="left")
    for column in ("check", "worst error", "tolerance", ""):
        table.add_column(column, justify="left" if column == "check" else "right")
    for c in checks:
        table.add_row(c.name, f"{c.worst:.2e}", f"{c.tolerance:.0e}", "[green]ok[/]" if c.passed else "[red]FAIL[/]")
    _console().print(table)
    return EXIT_OK if all(c.passed for c in checks) else EXIT_FAILURE


#: What each backend needs on Debian and Ubuntu (found with ``dpkg -S`` on the libraries a working
#: backend loads: libEGL.so.1, libEGL_mesa.so.0, dri/swrast_dri.so, libOpenGL.so.0; libOSMesa.so.6).
INSTALL_HINTS = {
    "egl": "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0",
    "osmesa": "apt-get install libosmesa6",
}


def _probe_backend(backend: str) -> tuple[bool, str]:
    """``(renders, detail)`` of a 32x32 render in a child process with ``MUJOCO_GL=backend``; the whole reason."""
    import subprocess

    code = ("import mujoco\n"
            "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\".1\"/></worldbody></mujoco>')\n"
            "r = mujoco.Renderer(m, 32, 32); d = mujoco.MjData(m); mujoco.mj_forward(m, d)\n"
            "r.update_scene(d); img = r.render(); r.close(); print(img.shape)\n")
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    try:
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        return False, "timed out after 60 s"
    if done.returncode == 0:
        return True, "renders"
    return False, (done.stderr.strip().splitlines() or [f"failed (exit status {done.returncode})"])[-1]


def _ffmpeg_version(executable: str) -> str:
    import subprocess

    try:
        done = subprocess.run([executable, "-version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as err:
        return f"cannot run: {err}"
    words = (done.stdout.splitlines() or ["?"])[0].split()
    return " ".join(words[:3]) if words[:2] == ["ffmpeg", "version"] else " ".join(words[:6])


def _mediapy_round_trip() -> tuple[bool, str]:
    """Whether mediapy writes a small MP4 and reads it back, with the ffmpeg ``import fuzzy_sm`` gave it."""
    import tempfile
    from pathlib import Path

    import mediapy
    import numpy as np

    frames = np.zeros((4, 32, 48, 3), dtype=np.uint8)
    frames[:, :, :24] = 200
    try:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "check.mp4"
            mediapy.write_video(path, frames, fps=10)
            back = mediapy.read_video(path)
    except Exception as err:  # mediapy reports a missing or failing ffmpeg with several exception types
        return False, " ".join(str(err).split()) or type(err).__name__
    if back.shape != frames.shape:
        return False, f"read back {back.shape} frames, wrote {frames.shape}"
    return True, f"writes and reads back an MP4 ({len(back)} frames of {back.shape[2]}x{back.shape[1]})"


#: What doctor lists, as ``(label, distribution, optional)``: the packages whose versions decide whether
#: the figures reproduce or the environment layer works (docs/dependencies.md).
VERSIONED = (("mujoco", "mujoco", False), ("dm_control", "dm-control", False), ("numba", "numba", False),
             ("numpy", "numpy", False), ("gymnasium", "gymnasium", True))


def _say_versions(say) -> bool:
    """One line per :data:`VERSIONED` package: its version and whether fuzzy_sm's declared range admits it.

    Returns whether every installed one is within its range (an optional one may be missing).
    """
    from packaging.specifiers import InvalidSpecifier, SpecifierSet  # matplotlib's own dependency

    from .._versions import declared_range, installed

    inside = True
    for label, distribution, optional in VERSIONED:
        version, wanted = installed(distribution), declared_range(distribution)
        if version is None:
            say(f"{label:<12} not installed" + (" (optional: pip install -e \".[gymnasium]\")" if optional else ""))
            inside = inside and optional
            continue
        try:
            fits = wanted is None or SpecifierSet(wanted).contains(version, prereleases=True)
        except InvalidSpecifier:
            fits = True
        note = "" if wanted is None else (f" (fuzzy_sm declares {wanted}: " + ("ok)" if fits else
                                          f"[red]outside it[/]; pip install '{distribution}{wanted}')"))
        say(f"{label:<12} {version}{note}")
        inside = inside and fits
    return inside


def command_doctor(args) -> int:
    """Versions against the declared ranges, dm_control tried for real, every GL backend with an install hint for
    each one that fails, ffmpeg and mediapy's round trip; exit 1 where anything is wrong."""
    import mujoco
    from rich.markup import escape

    from ..envs.compatibility import CHECK_MODEL, dm_control_problem

    from ..render import ffmpeg_executable

    console = _console()

    def say(text: str) -> None:  # whole lines, never cut: the reason of a failure is its last words
        console.print(text, soft_wrap=True)

    say(f"fuzzy_sm     {__import__('fuzzy_sm').__version__}")
    say(f"python       {sys.version.split()[0]}")
    paired = _say_versions(say)
    problem = dm_control_problem()
    if problem is None:
        say(f"  dm_control [green]ok[/]: builds, steps and reads by name the bundled {CHECK_MODEL} with MuJoCo "
            f"{mujoco.__version__}")
    else:
        say(f"  dm_control [red]no[/]: {escape(problem)}")
    backend = os.environ.get("MUJOCO_GL", "(unset: mujoco was imported first)")
    say(f"MUJOCO_GL    {backend} ({'set by you' if chosen_by_user() else 'default; osmesa is the fallback'})")
    working = []
    for backend in ("egl", "osmesa"):
        ok, detail = _probe_backend(backend)
        working += [backend] if ok else []
        say(f"  {backend:<10} {'[green]ok[/]' if ok else '[red]no[/]'}: {escape(detail)}")
        if not ok:
            say(f"  {'':<10} to install it (Debian, Ubuntu): {INSTALL_HINTS[backend]}")
    if not working:
        say("[red]no OpenGL backend renders here: every command still runs and writes every output but the video[/]")
    ffmpeg = ffmpeg_executable()
    say(f"ffmpeg       {escape(ffmpeg) if ffmpeg else '[red]not found[/] (pip install imageio-ffmpeg)'}"
        + (f" ({escape(_ffmpeg_version(ffmpeg))})" if ffmpeg else ""))
    readable, detail = _mediapy_round_trip() if ffmpeg else (False, "no ffmpeg")
    say(f"  mediapy    {'[green]ok[/]' if readable else '[red]no[/]'}: {escape(detail)}")
    healthy = working and ffmpeg and readable and problem is None and paired
    return EXIT_OK if healthy else EXIT_FAILURE
