"""fuzzy_sm: a MuJoCo physics-validated testbed for fuzzy sliding-mode control.

Data flow: scenario (``scenario.py``) -> plant (``plants/``) + controller
(``control/``) + disturbances and references (``sim/``) -> closed loop
(``sim/loop.py``) -> log -> metrics (``metrics.py``), plots (``plots.py``) and
video (``render.py``); ``runner.py`` ties them together for the CLI (``cli.py``).
"""

from ._version import __version__
from .metrics import register_metric
from .plugins import load_plugin
from .registry import register_controller

__all__ = ["__version__", "load_plugin", "register_controller", "register_metric"]
