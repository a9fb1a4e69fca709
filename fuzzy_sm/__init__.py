"""fuzzy_sm: a MuJoCo physics-validated testbed for fuzzy sliding-mode control.

Data flow: scenario (``scenario/``) -> plant (``plants/``) + controller
(``control/``) + disturbances and references (``sim/``) -> closed loop
(``engine/``) -> log (``log.py``) -> metrics (``metrics.py``), plots (``plots.py``) and
video (``render.py``); ``runner.py`` ties them together for the CLI (``cli.py``),
``api.py`` for Python:

* :func:`load` a scenario (bundled name or path) -> :class:`Scenario`, changed with
  :meth:`Scenario.replace`;
* :func:`simulate` it in memory -> :class:`Run` (arrays, ``run["S"]``, ``metrics``,
  ``plot()``, ``video()``, ``save(folder)``);
* :func:`compare`, :func:`sweep` and :func:`tune`, as ``fuzzy-sm compare``, ``fuzzy-sm sweep`` and
  ``fuzzy-sm tune`` (:class:`TuneResult`; :func:`fuzzy_sm.tune.evaluate`, :func:`fuzzy_sm.tune.load_space`);
* :func:`register_controller`, :func:`register_metric` and :func:`load_plugin` add
  your own (:mod:`fuzzy_sm.registry`, :mod:`fuzzy_sm.plugins`).

``fuzzy_sm.compare``, ``fuzzy_sm.sweep`` and ``fuzzy_sm.tune`` are also the modules of those
commands; calling them calls :func:`fuzzy_sm.api.compare`, :func:`fuzzy_sm.api.sweep` and
:func:`fuzzy_sm.api.tune`.
"""

# MuJoCo reads MUJOCO_GL when it is first imported: choose before any module of ours imports it.
from ._gl import choose_backend as _choose_gl_backend

_choose_gl_backend()

# mediapy reads and writes videos with an ffmpeg program: ours, set when mediapy is imported (fuzzy_sm/_ffmpeg.py).
from ._ffmpeg import point_mediapy_at_ffmpeg as _point_mediapy_at_ffmpeg  # noqa: E402

_point_mediapy_at_ffmpeg()

import types as _types  # noqa: E402
from importlib import import_module as _import_module  # noqa: E402

from . import api as _api  # noqa: E402
from ._version import __version__  # noqa: E402
from .api import Run, Scenario, SweepResult, TuneResult, bundled_scenarios, load, scenarios_folder, simulate  # noqa: E402
from .metrics import register_metric  # noqa: E402
from .plugins import load_plugin  # noqa: E402
from .registry import (  # noqa: E402
    register_controller,
    register_disturbance,
    register_plant,
    register_reference,
    register_signal,
)


class _CallableModule(_types.ModuleType):
    """A module that is also the API function of its name.

    ``fuzzy_sm.compare`` and ``fuzzy_sm.sweep`` name modules that the CLI and the tests
    import (``from fuzzy_sm import sweep as sweeps``); the API wants them callable too
    (``fuzzy_sm.compare([a, b])``). A plain function bound here would be replaced by the
    module, or would replace it for ``import fuzzy_sm.sweep as sweeps``.
    """

    def __call__(self, *args, **kwargs):
        return getattr(_api, self.__name__.rpartition(".")[2])(*args, **kwargs)


for _name in ("compare", "sweep", "tune"):
    _import_module(f"{__name__}.{_name}").__class__ = _CallableModule
compare = _import_module(f"{__name__}.compare")
sweep = _import_module(f"{__name__}.sweep")
tune = _import_module(f"{__name__}.tune")
del _name

__all__ = ["Run", "Scenario", "SweepResult", "TuneResult", "__version__", "bundled_scenarios", "compare", "load",
           "load_plugin", "register_controller", "register_disturbance", "register_metric", "register_plant",
           "register_reference", "register_signal", "scenarios_folder", "simulate", "sweep", "tune"]
