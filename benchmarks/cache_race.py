"""Do processes that compile one cached closure's specialisations at once get back each other's code?

numba's on-disk cache keeps every specialisation of a function in one index file and numbered
data files. Processes that save specialisations of one function at the same instant can pick
the same data file, and the index then maps a key to another key's machine code
(docs/performance.md, "The compiled-code cache"). This script makes that happen as often as it can:

* ``--workers`` long-lived processes (default 8), each started once;
* per round, every worker waits for the same instant, then builds ``--per-worker`` closures
  ``make(c)`` (``f(x) = x + c``, ``c`` distinct across workers and rounds) and calls each once, so
  that it is compiled and saved into the shared cache (``NUMBA_CACHE_DIR``, empty at the start);
  with ``--kind tuples``, one function instead, called on a tuple of ``c + 1`` numbers (a
  specialisation per length, all of them in that one function's index); with ``--kind loops``, a short
  dip_smc run on the compiled path whose disturbances have a structure of their own per ``c`` (its
  closed loop is a specialisation of ``make_loop``'s closures), checked against the Python path;
* then one worker builds every closure of the round again (a new dispatcher, nothing in memory:
  it loads from disk) and checks its value.

``--mode numba`` uses ``numba.njit(cache=True)`` itself (the demonstration of the bug);
``--mode fuzzy_sm`` this package's :func:`fuzzy_sm.fuzzy.kernels.njit` (its cache). It prints one
line, ``<mode>: <bad> of <rounds> rounds loaded another closure's code (<wrong> wrong loads of
<loads>), <seconds> s``, and with ``--json`` the same as a JSON object. Run::

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/cache_race.py --mode numba --rounds 30
    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/cache_race.py --mode fuzzy_sm --rounds 30
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import time
from pathlib import Path

MODE = os.environ.get("CACHE_RACE_MODE", "numba")


def _decorator():
    """``numba.njit(cache=True)``, with this package's cache where ``--mode fuzzy_sm`` (what its ``njit`` applies).

    The cache's module is loaded from its file, without importing the package (whose front door takes a
    second or two per process): ``fuzzy_sm/kernel_cache.py``'s ``make_safe``, or, in a version of the
    package without it, ``fuzzy_sm/compiled.py``'s ``cache_closure``.
    """
    import numba

    plain = numba.njit(cache=True)
    if MODE != "fuzzy_sm":
        return plain
    global _SAFE
    if _SAFE is None:
        folder = Path(importlib.util.find_spec("fuzzy_sm").submodule_search_locations[0])
        for file, name in (("kernel_cache.py", "make_safe"), ("compiled.py", "cache_closure")):
            if (folder / file).exists():
                spec = importlib.util.spec_from_file_location(f"_race_{file[:-3]}", folder / file)
                module = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(module)
                _SAFE = getattr(module, name)
                break
    return lambda f: _SAFE(plain(f))


_SAFE = None


def make(c: float):
    """A closure over ``c``: one specialisation of ``make.<locals>.f`` per value, all in one cache."""
    njit = _decorator()

    def f(x):
        return x + c

    return njit(f)


def _tuple_sum():
    """One cached function whose specialisations are tuples of different lengths: all in one index."""
    global _SUM
    if _SUM is None:
        def total(t):
            s = 0.0
            for v in t:
                s += v
            return s + len(t) * 1000.0

        _SUM = _decorator()(total)
    return _SUM


_SUM = None
KIND = os.environ.get("CACHE_RACE_KIND", "closures")


#: The disturbance channels' shapes of ``--kind loops``: each pair is a structure of its own (its kernels).
SHAPES = ("sin(t)", "cos(t)", "tanh(t)", "exp(-t)", "t", "sin(t)*cos(t)", "sin(t)+cos(t)", "1")


def run_structure(c: int, compiled: bool = True) -> float:
    """``--kind loops``: a 0.2 s dip_smc run with disturbances of structure ``c`` (compiled, or the Python
    path); the sum of |x| over the run."""
    import numpy as np

    import fuzzy_sm
    from fuzzy_sm.engine import compiled as engine_compiled
    from fuzzy_sm.scenario import build

    engine_compiled.make_loop.cache_clear()  # a new loop every time: compiled or loaded from disk
    d = {"d1": f"0.08*{SHAPES[c % 8]}", "d2": f"0.08*{SHAPES[(c // 8) % 8]}"}
    scenario = fuzzy_sm.load("dip_smc").replace({"simulation.duration": 0.2, "disturbances[0].d": d,
                                                  "initial_state": ["10*pi/180", 0, "-2*pi/180", 0, 0.2, 0]})
    loop = build(scenario.loaded).loop
    loop.engine.compile_min_steps = 0 if compiled else 10**12
    result = loop.run()
    assert (loop.engine.compiled_reason is None) == compiled, loop.engine.compiled_reason
    return float(np.abs(result.log.x).sum())


def _value(c: int) -> float:
    """``make(c)(1.0)`` (a closure per c), the one function on a tuple of ``c + 1`` ones, or a run of
    structure ``c``; a fresh dispatcher each time, so that it is compiled or loaded from disk, never found
    in memory."""
    if KIND == "closures":
        return make(float(c))(1.0)
    if KIND == "loops":
        return run_structure(c)
    global _SUM
    _SUM = None
    return _tuple_sum()((1.0,) * (c + 1))


def _wrong(c: int) -> bool:
    """Whether the code loaded for ``c`` gives another value, or fails (code of another tuple length)."""
    try:
        value, expected = _value(c), _expected(c)
        return not abs(value - expected) <= 1e-9 * abs(expected)  # libm's sin against numpy's: ulps
    except Exception:  # noqa: BLE001 - numba refuses a 13-tuple for the machine code of a 12-tuple
        return True


def _expected(c: int) -> float:
    if KIND == "loops":  # the Python path: what an empty cache gives (the compiled path is the same bits)
        return run_structure(c, compiled=False)
    return 1.0 + c if KIND == "closures" else (c + 1) * 1001.0


def worker() -> None:
    """Answer the parent's rounds on stdin: ``<start time> <first c> <count>``, then ``<first> <end>`` to check."""
    if KIND == "loops":  # imports outside the timed rounds
        import fuzzy_sm.scenario  # noqa: F401
    else:  # a constant of its own: compiled in every worker, whose numba counters then stay in step
        make(-1.0 - os.getpid())(0.0)
    print("ready", flush=True)
    for line in iter(sys.stdin.readline, ""):
        start, first, count = line.split()
        start, first, count = float(start), int(first), int(count)
        time.sleep(max(0.0, start - time.time()))
        for c in range(first, first + count):
            _value(c)
        print("saved", flush=True)
        first_of_round, every = (int(x) for x in sys.stdin.readline().split())  # all have saved: check these
        wrong = [c for c in range(first_of_round, every) if _wrong(c)]
        print(json.dumps(wrong), flush=True)


def race(mode: str, workers: int, rounds: int, per_worker: int, kind: str = "closures") -> dict:
    """Run the rounds; ``{"bad_rounds", "wrong_loads", "loads", ...}``."""
    env = dict(os.environ, CACHE_RACE_MODE=mode, CACHE_RACE_KIND=kind)
    procs = [subprocess.Popen([sys.executable, os.path.abspath(__file__), "--worker"], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True, env=env) for _ in range(workers)]
    started = time.perf_counter()
    bad_rounds = wrong_loads = loads = 0
    try:
        for p in procs:
            assert p.stdout.readline().strip() == "ready"
        for r in range(rounds):
            base = r * workers * per_worker  # distinct constants every round: new keys in the same index
            at = time.time() + 0.2
            for i, p in enumerate(procs):
                p.stdin.write(f"{at} {base + i * per_worker} {per_worker}\n")
                p.stdin.flush()
            for p in procs:
                assert p.stdout.readline().strip() == "saved"
            for i, p in enumerate(procs):  # one process checks them all (a fresh dispatcher loads from disk)
                p.stdin.write(f"{base} {base + (workers * per_worker if i == 0 else 0)}\n")
                p.stdin.flush()
            # every worker checks only this round's constants (the previous rounds' are counted already)
            wrong = set()
            for p in procs:
                wrong |= set(json.loads(p.stdout.readline()))
            loads += workers * per_worker
            wrong_loads += len(wrong)
            bad_rounds += bool(wrong)
    finally:
        for p in procs:
            p.stdin.close()
        for p in procs:
            p.wait(timeout=60)
    mode = "fuzzy_sm" if kind == "loops" else mode  # a loop is always this package's
    return {"mode": mode, "kind": kind, "workers": workers, "rounds": rounds, "per_worker": per_worker, "bad_rounds": bad_rounds,
            "wrong_closures": wrong_loads, "loads": loads, "seconds": round(time.perf_counter() - started, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", choices=("numba", "fuzzy_sm"), default="numba")
    parser.add_argument("--kind", choices=("closures", "tuples", "loops"), default="closures",
                        help="closures: make(c) per c; tuples: one function, a tuple length per c (one index); "
                             "loops: the compiled closed loop of dip_smc with a disturbance structure per c")
    parser.add_argument("--workers", type=int, default=8)
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--per-worker", type=int, default=1)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        return worker()
    if not os.environ.get("NUMBA_CACHE_DIR"):
        parser.error("set NUMBA_CACHE_DIR to an empty folder (the race is measured on an empty cache)")
    result = race(args.mode, args.workers, args.rounds, args.per_worker, args.kind)
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{result['mode']} {result['kind']}: {result['bad_rounds']} of {result['rounds']} rounds loaded another closure's code "
              f"({result['wrong_closures']} wrong closures of {result['rounds'] * args.workers * args.per_worker}), "
              f"{result['seconds']} s")


if __name__ == "__main__":
    main()
