"""The compiled-code cache (fuzzy_sm/kernel_cache.py, docs/performance.md "The compiled-code cache").

numba's own cache lets processes that compile one function's specialisations at the same time
map a key to another key's machine code. These tests start many processes at once on an empty
cache and check every specialisation in a fresh process; they check that a wrong entry,
made by hand, is refused and compiled again; and that the closed loop's structure stamp is
checked before a run's first period.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

from fuzzy_sm import compiled, kernel_cache
from fuzzy_sm.fuzzy.kernels import njit

pytestmark = pytest.mark.skipif(not compiled.available(), reason=str(compiled.UNAVAILABLE))
RACE = ROOT / "benchmarks" / "cache_race.py"


def race(tmp_path, kind, rounds, per_worker, workers=8):
    """benchmarks/cache_race.py on an empty cache: its JSON result."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), FUZZY_SM_KERNEL_CACHE=str(tmp_path / "kernels"),
               PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, str(RACE), "--mode", "fuzzy_sm", "--kind", kind, "--rounds", str(rounds),
                           "--per-worker", str(per_worker), "--workers", str(workers), "--json"],
                          capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.splitlines()[-1]), done.stderr


def test_eight_processes_compiling_at_once_never_load_each_others_code(tmp_path):
    """Eight processes compile closures of one factory (a structure each, as make_loop's loops are) at the same
    instant, two each, on an empty cache; a fresh dispatcher loads each from disk and checks its value. Through
    main's cache (before this change) another closure's machine code came back in 3 of 4 such rounds
    (docs/performance.md, "The compiled-code cache"): three rounds miss it about once in 60."""
    result, stderr = race(tmp_path, "closures", rounds=3, per_worker=2)
    assert result["loads"] == 3 * 8 * 2
    assert (result["bad_rounds"], result["wrong_closures"]) == (0, 0), result
    assert "another specialisation" not in stderr  # nothing wrong was even saved: the check never fired


@pytest.mark.slow  # 20 rounds of closures and 10 of one function's tuples (minutes on 2 cores)
def test_many_rounds_of_processes_compiling_at_once(tmp_path):
    for kind, rounds in (("closures", 20), ("tuples", 10)):
        result, _ = race(tmp_path / kind, kind, rounds=rounds, per_worker=2)
        assert (result["bad_rounds"], result["wrong_closures"]) == (0, 0), result


@pytest.mark.slow  # eight cold dip_smc loops compiled at once (5-6 min on a loaded 2-core machine)
def test_eight_processes_compiling_closed_loops_at_once(tmp_path):
    """Eight dip_smc runs whose disturbances differ in structure, compiled by eight processes at the same
    instant on an empty cache, then each run again in one fresh process against the Python path. Before the
    closures were named by structure, 7 of the 8 came back with another structure's results."""
    result, _ = race(tmp_path, "loops", rounds=1, per_worker=1)
    assert (result["bad_rounds"], result["wrong_closures"]) == (0, 0), result


def make(c):
    """A closure over ``c``: each value a structure of its own (its own files)."""
    @njit
    def f(x):
        return x + c

    return f


def data_file(folder, c):
    """The one data file of ``make(c)``'s structure."""
    structure = kernel_cache.structure_digest(make(c).py_func)[:16]
    (found,) = [p for p in folder.rglob("*.nbc") if structure in p.name]
    return found


def test_a_data_file_of_another_key_is_refused_removed_and_compiled_again(tmp_path, monkeypatch, capsys):
    """An index that points at another specialisation's machine code (what numba's race leaves) is caught on
    load: the entry is removed, the function compiled again, and stderr says so once."""
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(kernel_cache, "_SAID", set())
    assert make(1.0)(1.0) == 2.0 and make(2.0)(1.0) == 3.0  # both compiled and saved
    data_file(tmp_path, 2.0).write_bytes(data_file(tmp_path, 1.0).read_bytes())  # 2.0's index -> 1.0's code
    assert make(2.0)(1.0) == 3.0  # a new dispatcher loads from disk: the forged entry is refused
    said = capsys.readouterr().err
    assert said.count("held machine code saved for another specialisation") == 1, said
    assert make(2.0)(1.0) == 3.0 and make(1.0)(1.0) == 2.0  # the new entry is this key's own
    assert capsys.readouterr().err == ""


def test_numba_s_files_without_the_digest_are_never_read(tmp_path, monkeypatch):
    """The files are named with the format: a cache numba wrote before this change is not opened."""
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    f = make(5.0)
    f(1.0)
    names = [p.name for p in tmp_path.rglob("*.nb*")]
    assert names and all(f".fsm{kernel_cache.FORMAT}." in name for name in names), names
    assert kernel_cache.is_cached(f) and kernel_cache.is_cached(make(5.0)) and not kernel_cache.is_cached(make(6.0))


def test_the_stamp_names_what_a_function_closes_over():
    """A stamp is read from the kernels' names and code, not their ids: a new closure over the same value has it."""
    here = kernel_cache.stamp(make(1.0), 3, True)
    assert kernel_cache.stamp(make(1.0), 3, True) == here and 0 < here < 2**56
    assert len({here, kernel_cache.stamp(make(2.0), 3, True), kernel_cache.stamp(make(1.0), 4, True)}) == 3


def short_run(duration=0.05):
    """A short cartpole_lqr run that takes the compiled path."""
    import fuzzy_sm
    from fuzzy_sm.scenario import build

    loop = build(fuzzy_sm.load("cartpole_lqr").replace({"simulation.duration": duration}).loaded).loop
    loop.engine.compile_min_steps = 0
    return loop


class Phases:
    """A progress that records its phases (the engine -> progress interface of a cold start)."""

    def __init__(self):
        self.said = []

    def __call__(self, fraction):
        self.said.append(fraction)

    def phase(self, text):
        self.said.append(text)


def test_a_cold_loop_tells_the_progress_it_is_compiling(monkeypatch):
    from fuzzy_sm.engine import compiled as engine_compiled

    loop = short_run()
    reference = loop.run()
    assert loop.engine.compiled_reason is None
    warm = Phases()
    loop.run(progress=warm)
    assert engine_compiled.COMPILING not in warm.said  # compiled in this process: no phase
    monkeypatch.setattr(kernel_cache, "is_cached", lambda dispatcher: False)  # as on an empty cache
    cold = Phases()
    result = loop.run(progress=cold)
    assert cold.said[:2] == [engine_compiled.COMPILING, None] and cold.said[-1] == 1.0
    np.testing.assert_array_equal(result.log.x, reference.log.x)


def test_a_loop_with_another_structure_s_stamp_is_compiled_again_and_said_once(monkeypatch, capsys):
    """The engine's own check: the loop's machine code returns a stamp; one that is not the structure's
    (a wrong cache entry) is never run. Here the expected stamp is altered instead of the code."""
    from fuzzy_sm.engine import compiled as engine_compiled

    loop = short_run()
    reference = loop.run()
    monkeypatch.setattr(kernel_cache, "_SAID", set())
    forgotten = []
    monkeypatch.setattr(kernel_cache, "forget", forgotten.append)  # keep the disk entries for later tests
    run, _ = engine_compiled.compiled_form(loop.engine, 0)
    real = engine_compiled.make_loop(*run.structure)
    monkeypatch.setattr(real, "structure", real.structure + 1)
    result = loop.run()
    assert forgotten == [real]  # its entries removed, a new dispatcher made and checked
    said = capsys.readouterr().err
    assert said.count("held another structure's machine code for this run's closed loop") == 1, said
    np.testing.assert_array_equal(result.log.x, reference.log.x)
    assert engine_compiled.make_loop(*run.structure) is not real


#: One process runs the issue's two scenarios: dip_smc from (10°, 0, -2°, 0, 0.2, 0), video off, the
#: disturbance "0" then "0.0873*sin(t)" on both channels; it prints max|d| and x5(end) of each, compiled,
#: then on the Python path (what an empty cache gives).
TWO_DISTURBANCES = """
import json, sys
import numpy as np
import fuzzy_sm
from fuzzy_sm.scenario import build
base = fuzzy_sm.load("dip_smc").replace({"initial_state": ["10*pi/180", 0, "-2*pi/180", 0, 0.2, 0],
                                         "outputs.video.enabled": False,
                                         "simulation.duration": float(sys.argv[1])})
out = []
for compiled in (True, False):
    for d in sys.argv[2:]:
        loop = build(base.replace({"disturbances[0].d": {"d1": d, "d2": d}}).loaded).loop
        loop.engine.compile_min_steps = 0 if compiled else 10**15
        result = loop.run()
        assert (loop.engine.compiled_reason is None) == compiled
        out.append([float(np.abs(result.log.disturbance).max()), float(result.log.x[-1, 4])])
print(json.dumps(out))
"""


@pytest.mark.slow  # two cold dip_smc loops compiled by parallel processes, then 4 runs of 10 s (≈ 1-2 min)
def test_the_two_disturbance_runs_of_the_issue_both_get_their_own_code(tmp_path):
    """Two processes at once fill an empty cache with the two structures, each process compiling them in
    the other's order; then one fresh process runs both: each gets its own disturbance (issue 26: the second
    used to come back with the first one's machine code, max|d| = 0)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), FUZZY_SM_KERNEL_CACHE=str(tmp_path / "k"),
               PYTHONPATH=str(ROOT))
    zero, sine = "0", "0.0873*sin(t)"
    fill = [subprocess.Popen([sys.executable, "-c", TWO_DISTURBANCES, "0.2", *order], env=env, cwd=tmp_path,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            for order in ((zero, sine), (sine, zero))]
    for process in fill:
        assert process.wait(timeout=900) == 0, process.stderr.read()[-2000:]
    done = subprocess.run([sys.executable, "-c", TWO_DISTURBANCES, "10", zero, sine], capture_output=True,
                          text=True, env=env, cwd=tmp_path, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    (d0, x0), (d1, x1), (p0, px0), (p1, px1) = json.loads(done.stdout.splitlines()[-1])
    assert d0 == 0.0 and d1 == pytest.approx(0.0873, rel=1e-6)  # each its own disturbance, compiled
    assert x0 == pytest.approx(0.0041, abs=5e-5) and x1 == pytest.approx(0.4412, abs=5e-5)  # the issue's figures
    assert (d0, d1) == (p0, pytest.approx(p1, rel=1e-9))  # and the Python path's (an empty cache's)
    assert x0 == pytest.approx(px0, rel=1e-9, abs=1e-12) and x1 == pytest.approx(px1, rel=1e-9)
    assert "compiled again" not in done.stderr  # nothing wrong was saved, so nothing was caught


def test_a_piped_run_prints_the_compiling_phase_at_once(monkeypatch, capsys):
    """Off a terminal the phase is a line of its own, with no delay (the compile is what takes the time)."""
    from fuzzy_sm.cli import progress
    from fuzzy_sm.engine import compiled as engine_compiled

    monkeypatch.setattr(progress, "stderr_is_terminal", lambda: False)
    monkeypatch.delenv(progress.QUIET_VARIABLE, raising=False)
    shown = progress.RunProgress("simulating dip_smc", 10.0)
    shown.phase(engine_compiled.COMPILING)
    shown.phase(None)
    assert capsys.readouterr().err == "simulating dip_smc: compiling the closed loop (first run on this machine)\n"
    monkeypatch.setenv(progress.QUIET_VARIABLE, "1")
    progress.RunProgress("simulating dip_smc", 10.0).phase(engine_compiled.COMPILING)
    assert capsys.readouterr().err == ""
