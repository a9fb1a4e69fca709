"""``fuzzy-sm validate`` and ``fuzzy-sm doctor``: is the physics right, and does this machine render?"""

from __future__ import annotations

import os
import sys

from .._gl import chosen_by_user
from ..errors import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK
from .common import _console


def command_validate(args) -> int:
    import mujoco
    from rich.table import Table

    from ..plants import ModelNotFoundError, ModelStructureError, load
    from ..plants.validation import cross_check

    try:
        model, plant, path = load(args.model)
    except ModelNotFoundError as err:
        print(f"{args.model}: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as err:
        kind = "structure" if isinstance(err, ModelStructureError) else "MuJoCo"
        print(f"{args.model}: {kind}: {' '.join(str(err).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
    checks = cross_check(model, plant, samples=args.samples, seed=args.seed)
    table = Table(title=f"{path.name}: analytic {type(plant).__name__} vs MuJoCo {mujoco.__version__}, "
                        f"{args.samples} random states", title_justify="left")
    for column in ("check", "worst error", "tolerance", ""):
        table.add_column(column, justify="left" if column == "check" else "right")
    for c in checks:
        table.add_row(c.name, f"{c.worst:.2e}", f"{c.tolerance:.0e}", "[green]ok[/]" if c.passed else "[red]FAIL[/]")
    _console().print(table)
    return EXIT_OK if all(c.passed for c in checks) else EXIT_FAILURE


def _probe_backend(backend: str) -> tuple[bool, str]:
    import subprocess

    code = ("import mujoco\n"
            "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\".1\"/></worldbody></mujoco>')\n"
            "r = mujoco.Renderer(m, 32, 32); d = mujoco.MjData(m); mujoco.mj_forward(m, d)\n"
            "r.update_scene(d); img = r.render(); r.close(); print(img.shape)\n")
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    try:
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        return False, "timed out"
    if done.returncode == 0:
        return True, "renders"
    return False, (done.stderr.strip().splitlines() or ["failed"])[-1][:120]


def command_doctor(args) -> int:
    import mujoco
    import numpy

    from ..render import ffmpeg_executable

    console = _console()
    console.print(f"fuzzy_sm     {__import__('fuzzy_sm').__version__}")
    console.print(f"python       {sys.version.split()[0]}")
    console.print(f"mujoco       {mujoco.__version__}")
    console.print(f"numpy        {numpy.__version__}")
    backend = os.environ.get("MUJOCO_GL", "(unset: mujoco was imported first)")
    console.print(f"MUJOCO_GL    {backend} ({'set by you' if chosen_by_user() else 'default; osmesa is the fallback'})")
    working = []
    for backend in ("egl", "osmesa"):
        ok, detail = _probe_backend(backend)
        working += [backend] if ok else []
        console.print(f"  {backend:<10} {'[green]ok[/]' if ok else '[red]no[/]'}: {detail}")
    ffmpeg = ffmpeg_executable()
    console.print(f"ffmpeg       {ffmpeg or '[red]not found[/]'}")
    if not working:
        console.print("[red]no OpenGL backend renders: videos are unavailable (try: apt-get install libosmesa6)[/]")
    return EXIT_OK if working and ffmpeg else EXIT_FAILURE

