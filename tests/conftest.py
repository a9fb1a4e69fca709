import os
import sys
from pathlib import Path

# Tests render videos offscreen; choose the backend before anything imports mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

import pytest  # noqa: E402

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
