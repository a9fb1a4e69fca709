"""The ffmpeg that videos are written and read with: the binary shipped by imageio-ffmpeg.

mediapy runs an ``ffmpeg`` program to write and to read videos, and looks for one
on ``PATH`` unless told otherwise (``mediapy.set_ffmpeg``). Our writer always uses
imageio-ffmpeg's binary (its version is pinned in pyproject.toml: it is one that
mediapy can also read with), and ``import fuzzy_sm`` points mediapy at the same
binary, so that ``mediapy.read_video`` reads our MP4s in the same environment
without a system ffmpeg.

Importing mediapy costs about half a second, more than the rest of
``import fuzzy_sm``, so it is not imported here: :func:`point_mediapy_at_ffmpeg`
installs an import hook that configures mediapy when something first imports it
(or configures it at once when it is imported already). A path the user gave
``mediapy.set_ffmpeg`` before importing ``fuzzy_sm`` is kept.
"""

from __future__ import annotations

import importlib.util
import shutil
import sys

#: mediapy's own default: look for ``ffmpeg`` on PATH.
_MEDIAPY_DEFAULT = "ffmpeg"


def ffmpeg_executable() -> str | None:
    """The ffmpeg binary shipped by imageio-ffmpeg, else one on ``PATH``, else ``None``."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return shutil.which("ffmpeg")


def configure(mediapy, *, keep_users_choice: bool = True) -> None:
    """Point ``mediapy`` at :func:`ffmpeg_executable` (unless the user already chose one)."""
    chosen = getattr(getattr(mediapy, "_config", None), "ffmpeg_name_or_path", _MEDIAPY_DEFAULT)
    if keep_users_choice and str(chosen) != _MEDIAPY_DEFAULT:
        return
    executable = ffmpeg_executable()
    if executable is not None:
        mediapy.set_ffmpeg(executable)


class _ConfiguringLoader:
    """mediapy's own loader, which then runs :func:`configure` on the new module (a loader by protocol:
    ``importlib.abc`` is not imported, it would cost more than the rest of this module)."""

    def __init__(self, loader):
        self._loader = loader

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module) -> None:
        self._loader.exec_module(module)
        configure(module, keep_users_choice=False)  # just imported: nobody chose yet

    def __getattr__(self, name):  # resource readers and the rest: the real loader's
        return getattr(self._loader, name)


class _MediapyHook:
    """Finds nothing itself: wraps the loader of the first ``import mediapy``, then leaves ``sys.meta_path``."""

    def find_spec(self, name, path=None, target=None):
        if name != "mediapy":
            return None
        _remove_hook()  # once, and never while the real finders look for it
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            return None
        spec.loader = _ConfiguringLoader(spec.loader)
        return spec


def _remove_hook() -> None:
    sys.meta_path[:] = [finder for finder in sys.meta_path if not isinstance(finder, _MediapyHook)]


def point_mediapy_at_ffmpeg() -> None:
    """Make mediapy use :func:`ffmpeg_executable`: now if it is imported, else when it is (module docstring)."""
    if "mediapy" in sys.modules:
        configure(sys.modules["mediapy"])
    elif not any(isinstance(finder, _MediapyHook) for finder in sys.meta_path):
        sys.meta_path.insert(0, _MediapyHook())
