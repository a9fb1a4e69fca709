import os
import sys
from pathlib import Path

# Tests render videos offscreen; choose the backend before anything imports mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
# The CLI's progress lines go to stderr when it is not a terminal; tests read stderr for one-line errors, so
# their child processes run quiet (tests/test_progress.py unsets it to test the lines themselves).
os.environ["FUZZY_SM_QUIET"] = "1"

import pytest  # noqa: E402


def pytest_configure(config):
    """The default suite checks its runs on the Python path of the engine, the slow suite on the compiled one.

    Compiling a loop costs seconds the first time on a machine, and each test worker would compile every
    structure its runs meet: the default suite raises the threshold of the compiled path instead, and the
    compiled path has its own tests there (tests/test_compiled_loop.py, tests/test_plant_kernels.py, which
    lower it). The slow suite (``-m slow``) keeps the threshold users get, so every bundled scenario's
    ``expect:`` block holds on the compiled path too. Child processes (the CLI tests) inherit it.
    """
    if (config.getoption("markexpr", "") or "").replace(" ", "") == "notslow":
        os.environ["FUZZY_SM_COMPILE_MIN_STEPS"] = str(10**12)
        from fuzzy_sm.engine import compiled

        compiled.COMPILE_MIN_STEPS = 10**12

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture
def root() -> Path:
    return ROOT


def cli(*args, cwd=None):
    """Run the CLI in a child process, as a user would."""
    import subprocess

    return subprocess.run([sys.executable, "-m", "fuzzy_sm", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=600)


def readme_table(root, first_row_label, page="README.md"):
    """The rows of the table of ``page`` (README.md, or a docs page such as ``docs/results.md``) whose first row
    starts with ``first_row_label``: label -> other cells."""
    import re

    lines = (root / page).read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_row_label}"))
    rows = {}
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        rows[cells[0]] = cells[1:]
    return rows


def locked_versions(root=None) -> dict[str, str]:
    """The versions pinned by requirements/constraints.txt (the lock the published figures came from)."""
    pins = {}
    for line in ((root or ROOT) / "requirements" / "constraints.txt").read_text().splitlines():
        name, equals, version = line.split("#")[0].strip().partition("==")
        if equals:
            pins[name.strip().lower().replace("_", "-")] = version.strip()
    return pins


def installed_as_locked(*distributions) -> bool:
    """Whether each of ``distributions`` is installed at the lock's version (docs/dependencies.md)."""
    from importlib import metadata

    pins = locked_versions()
    return all(metadata.version(name) == pins.get(name) for name in distributions)


def same_rounding_figure(shown: str, printed: str, tolerance: float) -> bool:
    """A rounding-level figure (``"1.6e-14"``) as other MuJoCo or numpy releases print it: the same text, or both
    under ``tolerance`` and within a factor of 10 of each other (docs/dependencies.md, "Figures tied to a version")."""
    if shown == printed:
        return True
    if "-" in (shown, printed):
        return False
    a, b = float(shown), float(printed)
    return a <= tolerance and b <= tolerance and (a == b or (a > 0 and b > 0 and 0.1 <= a / b <= 10))


def require_backend(backend: str) -> None:
    """Skip unless ``backend`` (egl or osmesa) renders here; fail instead where ``FUZZY_SM_REQUIRE_GL`` names it.

    ``.ci/run`` installs both backends and names them, so a video test there never skips: a skip is
    left only where the system package truly cannot be installed, and then the reason is printed.
    """
    from fuzzy_sm.cli.checks import INSTALL_HINTS, _probe_backend

    renders, detail = _probe_backend(backend)
    if renders:
        return
    why = f"MUJOCO_GL={backend} does not render here ({detail}); {INSTALL_HINTS[backend]}"
    if backend in os.environ.get("FUZZY_SM_REQUIRE_GL", "").replace(",", " ").split():
        pytest.fail(f"{why}, and FUZZY_SM_REQUIRE_GL requires it", pytrace=False)
    pytest.skip(why)


def _repository_files() -> set[str]:
    """Every file of the repository a test could litter, ignoring caches and the virtualenv."""
    skip = {".git", ".venv", ".pytest_cache", "__pycache__", ".ruff_cache"}
    found = set()
    for path in ROOT.rglob("*"):
        parts = path.relative_to(ROOT).parts
        if not skip.intersection(parts) and not parts[0].endswith(".egg-info") and parts[0] not in (".gl", ".whl"):
            found.add(path.relative_to(ROOT).as_posix())
    return found


@pytest.fixture(autouse=True, scope="session")
def no_test_leaves_files_in_the_repository():
    """Tests write only into their temporary folders (issue 12): the repository is unchanged after the session."""
    before = _repository_files()
    yield
    appeared = sorted(_repository_files() - before)
    assert not appeared, f"tests left files in the repository: {appeared[:10]}"
