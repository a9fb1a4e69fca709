"""fuzzy_sm: a MuJoCo physics-validated testbed for fuzzy sliding-mode control.

Data flow: scenario (``scenario.py``) -> plant (``plants/``) + controller
(``control/``) + disturbances and references (``sim/``) -> closed loop
(``sim/loop.py``) -> log -> metrics (``metrics.py``), plots (``plots.py``) and
video (``render.py``); ``runner.py`` ties them together for the CLI (``cli.py``).
"""

# MuJoCo reads MUJOCO_GL when it is first imported: choose before any module of ours imports it.
from ._gl import choose_backend as _choose_gl_backend

_choose_gl_backend()

__version__ = "0.1.0"
