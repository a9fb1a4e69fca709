"""Which form of the closed loop a run takes, recorded with the run (docs/engine.md, "Which path a run took").

:func:`choose` asks :func:`~.compiled.compiled_form` for the run's compiled loop and
adds what concerns a plugin's controller (a controller class defined outside
``fuzzy_sm``): its ``compiled_step`` must return a :class:`~fuzzy_sm.compiled.CompiledPart`
whose function is a numba dispatcher that compiles for the arguments the loop passes
(:meth:`fuzzy_sm.control.Controller.compiled_step`). It is compiled here, before the
loop, without being run, so that a step numba cannot type sends the run to the Python
path with the reason instead of failing inside the loop. When a plugin's controller
keeps a run on the Python path, the reason is said once per process on stderr, in one
line: a user controller 10x slower than the bundled ones should never be a surprise.

Every result records ``{"path": "compiled" | "interpreted", "reason": ...}``
(:func:`record`), which ``run.json``, the Python API's ``Run``, ``compare``'s table and a
sweep's ``results.csv`` carry.
"""

from __future__ import annotations

import sys

from .compiled import compiled_form

COMPILED, INTERPRETED = "compiled", "interpreted"
#: The lines already said on stderr in this process (each is said once).
_said: set[str] = set()


def record(reason: str | None) -> dict:
    """What a run records of its path: ``{"path", "reason"}`` (``reason`` None on the compiled path)."""
    return {"path": INTERPRETED if reason is not None else COMPILED, "reason": reason}


def is_plugin(owner) -> bool:
    """Whether ``owner``'s class is defined outside the ``fuzzy_sm`` package (a plugin's, a user's script)."""
    module = type(owner).__module__ or ""
    return not (module == "fuzzy_sm" or module.startswith("fuzzy_sm."))


def choose(engine, min_steps: int | None = None, form=compiled_form):
    """``(compiled run, None)`` or ``(None, why not)``, as ``form`` (:func:`~.compiled.compiled_form`), a plugin's
    step checked.

    Call after ``engine.reset()``. Where the reason is the plugin controller's, it is said on stderr once.
    """
    run, reason = form(engine, min_steps)
    controller = engine.controller
    if not is_plugin(controller):
        return run, reason
    if run is not None:
        reason = step_reason(controller, run.parts["control"], run)
        run = None if reason is not None else run
    if reason is not None and _about(controller, reason):
        say_once(f"fuzzy-sm: {reason}; it runs on the Python path (interpreted, several times slower: "
                 "docs/examples/README.md, \"A compiled step\")")
    return run, reason


def _about(controller, reason: str) -> bool:
    """Whether ``reason`` is the controller's own (not a short run, a batch, ``FUZZY_SM_BACKEND=numpy``)."""
    return type(controller).__name__ in reason or reason == getattr(controller, "compiled_reason", None)


def step_reason(controller, part, run) -> str | None:
    """Why a plugin controller's compiled step cannot be called by the loop (one line), or None.

    The step is compiled for the types of the arrays the loop passes it (``run``'s own buffers
    and the part's ``args``), and not run: nothing of the controller's state moves.
    """
    name = type(controller).__name__
    function, args = (part if isinstance(part, tuple) and len(part) == 2 else (None, None))
    try:
        from numba import typeof
        from numba.core.dispatcher import Dispatcher
    except ImportError:  # pragma: no cover - the compiled path needs numba
        return "numba is not installed on this platform"
    if function is None:
        return f"the {name}'s compiled_step returned {type(part).__name__}, not a CompiledPart(function, args)"
    if not isinstance(function, Dispatcher):
        return (f"the {name}'s compiled_step function {getattr(function, '__name__', function)!r} is not a numba "
                "function (decorate it with fuzzy_sm.fuzzy.kernels.njit)")
    leading = (0.0, run.x, run.r, run.r_dot, run.r_ddot, run.u, run.signals)
    try:
        function.compile(tuple(typeof(value) for value in leading + tuple(args)))
    except Exception as err:  # noqa: BLE001 -- user code: whatever numba says is the reason
        words = " ".join(str(err).split())
        return f"the {name}'s compiled_step does not compile: {type(err).__name__}: {words[:240]}"
    return None


def say_once(line: str) -> None:
    """``line`` on stderr, the first time it is asked for in this process."""
    if line not in _said:
        _said.add(line)
        print(line, file=sys.stderr, flush=True)


__all__ = ["COMPILED", "INTERPRETED", "choose", "is_plugin", "record", "say_once", "step_reason"]
