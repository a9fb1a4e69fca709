"""MuJoCo's OpenGL backend, chosen before ``mujoco`` is first imported.

MuJoCo reads ``MUJOCO_GL`` once, when it is imported, so the choice is made here,
by the first module ``fuzzy_sm/__init__.py`` imports; nothing of ours is imported
by this module. EGL renders on the CPU through Mesa on a headless machine; the
renderer (:mod:`fuzzy_sm.render`) falls back to OSMesa by itself unless the user
chose the backend. A user's own ``MUJOCO_GL`` is always honoured.
"""

import os
import sys

#: ``"1"``: the user set ``MUJOCO_GL``; ``"0"``: we set it to :data:`DEFAULT_BACKEND`.
CHOSEN_BY_USER = "FUZZY_SM_GL_CHOSEN_BY_USER"
DEFAULT_BACKEND = "egl"


def choose_backend() -> str | None:
    """Set ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) to EGL unless the user chose one; return the backend.

    A child process inherits our choice and keeps treating it as ours (``"0"``),
    so that its renderer may still fall back. When ``mujoco`` was imported before
    ``fuzzy_sm`` without ``MUJOCO_GL``, MuJoCo has already chosen its default and
    nothing is set (setting it now would misreport the backend in use).
    """
    if "MUJOCO_GL" not in os.environ:
        if "mujoco" in sys.modules:
            return None
        os.environ["MUJOCO_GL"] = DEFAULT_BACKEND
        os.environ.setdefault("PYOPENGL_PLATFORM", DEFAULT_BACKEND)
        os.environ[CHOSEN_BY_USER] = "0"
    elif not (os.environ.get(CHOSEN_BY_USER) == "0" and os.environ["MUJOCO_GL"] == DEFAULT_BACKEND):
        os.environ[CHOSEN_BY_USER] = "1"
    return os.environ["MUJOCO_GL"]


def chosen_by_user() -> bool:
    """Whether ``MUJOCO_GL`` is the user's choice (then the renderer never falls back)."""
    return os.environ.get(CHOSEN_BY_USER) == "1"
