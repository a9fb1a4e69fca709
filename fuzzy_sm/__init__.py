"""fuzzy_sm: a MuJoCo physics-validated testbed for fuzzy sliding-mode control.

Data flow: scenario (``scenario/``) -> plant (``plants/``) + controller
(``control/``) + disturbances and references (``sim/``) -> closed loop
(``engine/``) -> log (``log.py``) -> metrics (``metrics.py``), plots (``plots.py``) and
video (``render.py``); ``runner.py`` ties them together for the CLI (``cli/``),
``api.py`` for Python:

* :func:`load` a scenario (bundled name or path) -> :class:`Scenario`, changed with
  :meth:`Scenario.replace`;
* :func:`simulate` it in memory -> :class:`Run` (arrays, ``run["S"]``, ``metrics``,
  ``plot()``, ``video()``, ``save(folder)``);
* :func:`compare`, :func:`sweep`, :func:`tune` and :func:`ladder`, as ``fuzzy-sm compare``,
  ``fuzzy-sm sweep``, ``fuzzy-sm tune`` (:class:`TuneResult`; :func:`fuzzy_sm.tune.evaluate`,
  :func:`fuzzy_sm.tune.load_space`) and ``fuzzy-sm ladder``;
* :func:`register_controller`, :func:`register_metric`, :func:`register_disturbance` (and the
  other ``register_*``) and :func:`load_plugin` add your own (:mod:`fuzzy_sm.registry`,
  :mod:`fuzzy_sm.plugins`).

``fuzzy_sm.compare``, ``fuzzy_sm.sweep``, ``fuzzy_sm.tune`` and ``fuzzy_sm.ladder`` are also the
modules of those commands; calling them calls :func:`fuzzy_sm.api.compare`, :func:`fuzzy_sm.api.sweep`,
:func:`fuzzy_sm.api.tune` and :func:`fuzzy_sm.api.ladder` (:mod:`fuzzy_sm._callable`).

Importing the package is cheap: each of these names is imported when it is first used, so
``import fuzzy_sm`` loads neither MuJoCo nor numba (docs/performance.md, "Import time").
"""

# MuJoCo reads MUJOCO_GL when it is first imported: choose before any module of ours imports it.
from ._gl import choose_backend as _choose_gl_backend

_choose_gl_backend()

# mediapy reads and writes videos with an ffmpeg program: ours, set when mediapy is imported (fuzzy_sm/_ffmpeg.py).
from ._ffmpeg import point_mediapy_at_ffmpeg as _point_mediapy_at_ffmpeg  # noqa: E402

_point_mediapy_at_ffmpeg()

from importlib import import_module as _import_module  # noqa: E402

from ._version import __version__  # noqa: E402

# Every other public name is imported when it is first used (PEP 562), so that ``import fuzzy_sm``,
# ``fuzzy-sm --help`` and ``fuzzy-sm --version`` import neither MuJoCo nor numba (docs/performance.md, "Import time").
_WHERE = {"Run": "api", "Scenario": "api", "SweepResult": "api", "TuneResult": "api", "bundled_scenarios": "api",
          "load": "api", "scenarios_folder": "api", "simulate": "api", "register_metric": "metrics",
          "load_plugin": "plugins", "register_controller": "registry", "register_disturbance": "registry",
          "register_plant": "registry", "register_reference": "registry", "register_signal": "registry"}
# Modules that are also the API function of their name (fuzzy_sm/_callable.py).
_CALLABLE_MODULES = ("compare", "sweep", "tune", "ladder")
# A registration sees the built-in entries first: a plugin's name that clashes with a built-in one is
# refused when the plugin registers it, and a plugin may read or extend what is built in.
_REGISTERING = {"load_plugin", "register_controller", "register_disturbance", "register_metric", "register_plant",
                "register_reference", "register_signal"}


def __getattr__(name: str):
    if name in _CALLABLE_MODULES:
        return _import_module(f"{__name__}.{name}")  # the import binds it here, callable (fuzzy_sm/_callable.py)
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    if name in _REGISTERING:
        _import_module(f"{__name__}.scenario.builtins").load_builtins()
    value = getattr(_import_module(f"{__name__}.{_WHERE[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = ["Run", "Scenario", "SweepResult", "TuneResult", "__version__", "bundled_scenarios", "compare", "ladder",
           "load", "load_plugin", "register_controller", "register_disturbance", "register_metric", "register_plant",
           "register_reference", "register_signal", "scenarios_folder", "simulate", "sweep", "tune"]
