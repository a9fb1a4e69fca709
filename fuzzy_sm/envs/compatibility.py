"""Whether the installed dm_control works with the installed MuJoCo, and the fix when it does not.

dm_control's metadata is looser than its code: dm-control 1.0.52 declares ``mujoco>=4.0.1``
but its named indexer reads fields that MuJoCo 4.2 renamed (``AttributeError: 'MjModel'
object has no attribute 'efm0_L'``). A pip that resolves each package's newest release
within loose ranges can therefore install a pair that fails on first use. This module
tries the pair for real (a ``Physics`` of a bundled model, stepped, read by name) and
words a failure as one line naming both versions and the pair this package was tested
with, read from its own declared ranges (docs/dependencies.md).
"""

from __future__ import annotations

import functools

from .._versions import declared_range, installed

#: The bundled model every check builds: the smallest one, with a named joint and an actuator.
CHECK_MODEL = "cartpole"


def tested_pair_fix() -> str:
    """The pip command that installs the MuJoCo/dm_control pair this package declares (docs/dependencies.md)."""
    pins = [f"'{name}{declared_range(name) or ''}'" for name in ("mujoco", "dm-control")]
    return f"pip install {' '.join(pins)} (the pair fuzzy_sm is tested with; docs/dependencies.md)"


def _words(err: BaseException) -> str:
    return " ".join(f"{type(err).__name__}: {err}".split())


@functools.cache
def dm_control_problem() -> str | None:
    """``None`` where dm_control builds, steps and names a bundled model here; else the one-line diagnosis.

    The line names both versions, what failed and the fix. The result is cached: a process
    has one pair of installed versions.
    """
    import mujoco

    mujoco_version, dm_control_version = mujoco.__version__, installed("dm-control")
    if dm_control_version is None:
        return f"dm_control is not installed (MuJoCo {mujoco_version}): {tested_pair_fix()}"
    try:
        from dm_control.mujoco import Physics

        from .. import bundled

        physics = Physics.from_xml_path(str(bundled.folder("models") / f"{CHECK_MODEL}.xml"))
        physics.step()
        physics.named.data.qpos[0]  # the named indexer is where an incompatible pair breaks
    except Exception as err:  # any failure of the pair is reported, whatever dm_control raises
        return (f"dm_control {dm_control_version} does not work with MuJoCo {mujoco_version} "
                f"({_words(err)[:200]}): {tested_pair_fix()}")
    return None


def require_dm_control() -> None:
    """Raise :class:`~fuzzy_sm.errors.DependencyError` with :func:`dm_control_problem`'s line, if any."""
    from ..errors import DependencyError

    problem = dm_control_problem()
    if problem is not None:
        raise DependencyError(problem)


__all__ = ["CHECK_MODEL", "declared_range", "dm_control_problem", "installed", "require_dm_control",
           "tested_pair_fix"]
