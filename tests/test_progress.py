"""Progress of long commands when stderr is not a terminal: plain lines, and none with ``--quiet``."""

import os
import re
import subprocess
import sys

import pytest
import yaml
from conftest import ROOT, SCENARIOS

from fuzzy_sm.cli import make_parser
from fuzzy_sm.cli.progress import BatchProgress, RunProgress, clock

RUN_LINE = re.compile(r"simulating cartpole_lqr: (\d+\.\d) of 10 s simulated "
                      r"\((?:[\d.e+]+ simulated s per s|rate not known yet)\), elapsed \d+:\d\d, eta (?:\d+:\d\d|\?)")
BATCH_LINE = re.compile(r"compare: (?:\d of 2 runs done \((?:[\d.e+]+ runs/min|rate not known yet)\), "
                        r"elapsed \d+:\d\d, eta (?:\d+:\d\d|\?)"
                        r"|all 2 runs done, writing the (?:results|table|plot), elapsed \d+:\d\d"
                        r"|[02] runs in [\d.]+ s(?: \([\d.e+]+ runs/min\))?(?:, 2 found done)?"  # the phases' ends
                        r"|writing the (?:table|plot): [\d.]+ s"
                        r"|runs [\d.]+ s, writing the table [\d.]+ s, writing the plot [\d.]+ s; total [\d.]+ s)")


def lqr(tmp_path, duration, name="cartpole_lqr"):
    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["simulation"]["duration"], data["name"] = duration, name
    data.pop("expect", None)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def piped(tmp_path, *args, **env_changes):
    """The CLI with stdout and stderr piped (not terminals), progress on, a line every 0.05 s."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), **{"FUZZY_SM_PROGRESS_INTERVAL": "0.05", **env_changes})
    if "FUZZY_SM_QUIET" not in env_changes:
        env.pop("FUZZY_SM_QUIET", None)  # the suite runs quiet (conftest.py)
    return subprocess.run([sys.executable, "-m", "fuzzy_sm", *map(str, args)], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=300)


@pytest.mark.slow  # a whole CLI run in a subprocess (7 s)
def test_a_piped_run_reports_progress_on_stderr_and_quiet_silences_it(tmp_path):
    path = lqr(tmp_path, 10.0)
    done = piped(tmp_path, "run", path, "--out", tmp_path / "a", "--no-video")
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    simulated = [float(RUN_LINE.fullmatch(line).group(1)) for line in lines if " s simulated " in line]
    assert len(simulated) >= 2, done.stderr
    compiling = "simulating cartpole_lqr: compiling the closed loop (first run on this machine)"  # a cold cache
    phase = re.compile(r"cartpole_lqr: (?:loaded|compiled the closed loop|simulated 10 s|metrics computed|"
                       r"trajectory written|plot written|log and run.json written) .*|cartpole_lqr: "
                       r"(?:loading|writing the plot|writing trajectory.csv|computing the metrics|"
                       r"writing log.npz and run.json|compiling the closed loop .*), elapsed \d+:\d\d|"
                       r"cartpole_lqr: loading .*; total .*")  # the phases' lines (the tests above)
    assert all(RUN_LINE.fullmatch(line) or line in ("simulating cartpole_lqr: writing the plot", compiling)
               or phase.fullmatch(line) for line in lines), lines
    assert simulated == sorted(simulated) and 0 < simulated[-1] <= 10
    assert any("eta 0:" in line for line in lines if "simulated s per s" in line)
    assert "simulating" not in done.stdout  # results on stdout, progress on stderr
    # a line every 0.05 s: even a 1 s scenario would print some (the build alone takes longer)
    silent = piped(tmp_path, "run", lqr(tmp_path, 1.0), "--out", tmp_path / "a", "--no-video", "--quiet")
    assert silent.returncode == 0 and silent.stderr == "", silent.stderr
    assert "cartpole_lqr: ok" in silent.stdout


@pytest.mark.slow  # 7 s: a whole comparison in a subprocess (the piped run test stays)
def test_a_piped_comparison_reports_runs_done_and_quiet_silences_it(tmp_path):
    paths = [lqr(tmp_path, 6.0, "a"), lqr(tmp_path, 6.0, "b")]
    done = piped(tmp_path, "compare", *paths, "--out", tmp_path / "out", "--no-video")
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) >= 2 and all(BATCH_LINE.fullmatch(line) for line in lines), lines
    assert "  a: ok" in done.stdout and "  b: ok" in done.stdout
    silent = piped(tmp_path, "compare", *paths, "--out", tmp_path / "out", "--no-video", "--quiet")
    assert silent.returncode == 0 and silent.stderr == "", silent.stderr
    assert "  a: ok (reused)" in silent.stdout


def test_a_bad_progress_interval_is_one_line_of_bad_input(tmp_path):
    done = piped(tmp_path, "run", lqr(tmp_path, 0.1), "--no-video", "--out", tmp_path / "a",
                 FUZZY_SM_PROGRESS_INTERVAL="soon")
    assert done.returncode == 2 and done.stderr == ("FUZZY_SM_PROGRESS_INTERVAL: expected a positive number of "
                                                     "seconds, got 'soon'\n")


@pytest.mark.parametrize("command", ["run", "compare", "reproduce", "sweep", "tune"])
def test_every_command_with_progress_takes_quiet_and_says_so(command):
    commands = next(a for a in make_parser()._actions if a.dest == "command")
    text = " ".join(commands.choices[command].format_help().split())
    assert "--quiet show no progress" in text


def test_the_lines_count_rates_from_the_work_itself(monkeypatch):
    monkeypatch.delenv("FUZZY_SM_QUIET", raising=False)
    run = RunProgress("simulating x", duration=30.0)
    run.close()  # its ticker thread stops: it would go on printing into the worker's later tests
    run.started, run.first = 100.0, (101.0, 0.0)  # built for 1 s, then simulated 12 s in 3 s
    assert run.line(0.4, 104.0) == "simulating x: 12.0 of 30 s simulated (4 simulated s per s), elapsed 0:04, eta 0:04"
    batch = BatchProgress(None, "compare", 10)
    batch.advance(reused=True)  # found finished on disk: not part of the rate
    batch.advance()
    batch.advance()
    assert batch.line(60.0) == "compare: 3 of 10 runs done (2 runs/min), elapsed 1:00, eta 3:30"
    assert [clock(s) for s in (0.4, 75.2, 3725, float("nan"))] == ["0:00", "1:15", "1:02:05", "?"]
    monkeypatch.setenv("FUZZY_SM_QUIET", "1")  # what the suite sets: --quiet for every command
    assert RunProgress("x", 1.0).quiet and BatchProgress(None, "x", 1).quiet
    monkeypatch.setenv("FUZZY_SM_QUIET", "0")
    loud = RunProgress("x", 1.0)
    loud.close()
    assert not loud.quiet


# --- the phases of a run (docs/cli.md, "Progress") ------------------------------------------------------
SECONDS = r"(?:\d+\.\d\d? s|\d+:\d\d)"
PHASE_ENDS = [rf"tiny: loaded in {SECONDS}", rf"tiny: simulated 1 s in {SECONDS} \([\d.e+]+ s/s\)",
              rf"tiny: metrics computed in {SECONDS}", rf"tiny: trajectory written in {SECONDS}",
              rf"tiny: plot written in {SECONDS}", rf"tiny: video: 10 frames in {SECONDS}",
              rf"tiny: log and run.json written in {SECONDS}",
              rf"tiny: loading {SECONDS}, simulating {SECONDS}, metrics {SECONDS}, trajectory {SECONDS}, "
              rf"plot {SECONDS}, video {SECONDS}, writing {SECONDS}; total {SECONDS}"]
TICKS = re.compile(r"tiny: (?:loading|writing the plot|writing trajectory.csv|computing the metrics|"
                   r"writing log.npz and run.json), elapsed \d+:\d\d"
                   r"|tiny: video: (?:starting the renderer, elapsed \d+:\d\d|\d+ of 10 frames \(.*\), elapsed .*)"
                   r"|simulating tiny: .* of 1 s simulated .*")


def tiny(tmp_path, name="tiny", duration=1.0):
    """The LQR cart-pole, short, with a small video (as tests/test_video_tools.py's)."""
    data = yaml.safe_load((SCENARIOS / "cartpole_lqr.yaml").read_text())
    data["simulation"]["duration"], data["name"] = duration, name
    data["outputs"]["video"].update(width=64, height=48, fps=10)
    data.pop("expect", None)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_a_piped_run_says_each_phase_with_its_duration_in_order_and_a_summary(tmp_path):
    done = piped(tmp_path, "run", tiny(tmp_path), "--out", tmp_path / "a", FUZZY_SM_PROGRESS_INTERVAL="0.2")
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    ends = [line for line in lines if not TICKS.fullmatch(line)]
    if "no video" in done.stderr:  # a machine without OpenGL: every phase but the video's frames
        pytest.skip("no OpenGL renderer here")
    assert len(ends) == len(PHASE_ENDS) and all(re.fullmatch(p, e) for p, e in zip(PHASE_ENDS, ends, strict=True)), \
        lines
    assert "tiny: loading" not in done.stdout and "cartpole" not in done.stderr  # progress on stderr only


def _lines(capsys) -> list[str]:
    return capsys.readouterr().err.splitlines()


def test_a_cold_compile_is_a_phase_of_its_own_and_quiet_says_nothing(monkeypatch, capsys):
    from fuzzy_sm.cli.run_progress import RunProgress as Run
    from fuzzy_sm.engine.compiled import COMPILING

    monkeypatch.delenv("FUZZY_SM_QUIET", raising=False)
    monkeypatch.setenv("FUZZY_SM_PROGRESS_INTERVAL", "60")  # no ticks: only what the phases say
    run = Run("simulating x", 2.0, name="x", started=__import__("time").perf_counter() - 5)  # past the delay
    run.stage("simulating")  # what the runner says before the loop, which then compiles (compiled.py)
    run.phase(COMPILING)
    run.phase(None)
    run(0.5)
    run(1.0)
    run.stage("metrics")
    run.stage("video")
    run.frames(5, 5)
    run.finish()
    run.close()
    lines = _lines(capsys)
    assert lines[3].startswith("x: simulated 2 s in ")
    assert [re.sub(r"[\d.e+]+ s\b", "N s", line) for line in lines] == [
        "x: loaded in N s", f"simulating x: {COMPILING}",
        "x: compiled the closed loop in N s (first run on this machine)",
        "x: simulated N s in N s (N s/s)", "x: metrics computed in N s",
        "x: video: 5 frames in N s", "x: loading N s, compiling N s, simulating N s, metrics N s, video N s; total N s"]
    assert [key for key, _ in run.durations] == ["loading", "compiling", "simulating", "metrics", "video"]
    quiet = Run("simulating x", 2.0, quiet=True)
    for step in (lambda: quiet.stage("simulating"), lambda: quiet.phase(COMPILING), lambda: quiet(1.0),
                 lambda: quiet.frames(1, 1), quiet.finish, quiet.close):
        step()
    assert _lines(capsys) == []


class _Terminal:
    """A stderr that says it is a terminal and keeps what rich draws on it."""

    def __init__(self):
        self.parts = []

    def write(self, text):
        self.parts.append(text)
        return len(text)

    def flush(self):
        pass

    def isatty(self):
        return True

    def fileno(self):
        raise OSError("not a real terminal")


def test_on_a_terminal_the_live_display_shows_the_current_phase(monkeypatch):
    from fuzzy_sm.cli.run_progress import RunProgress as Run

    monkeypatch.delenv("FUZZY_SM_QUIET", raising=False)
    monkeypatch.setenv("TERM", "xterm-256color")
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    run = Run("simulating x", 1.0, name="x", started=__import__("time").perf_counter() - 5)  # past the delay
    assert run.terminal and run.every is None
    run.stage("simulating")
    run(1.0)
    run.stage("video")
    run.frames(3, 10)
    deadline = __import__("time").perf_counter() + 5
    while "x: writing the video" not in "".join(terminal.parts) and __import__("time").perf_counter() < deadline:
        __import__("time").sleep(0.05)
    run.finish()
    run.close()
    drawn = "".join(terminal.parts)
    assert "x: writing the video" in drawn
    assert re.search(r"x: loading [\d.]+ s, simulating [\d.]+ s, video [\d.]+ s; total [\d.]+ s", drawn)


def test_a_batch_says_its_runs_and_writing_phases_and_a_summary(monkeypatch, capsys):
    monkeypatch.delenv("FUZZY_SM_QUIET", raising=False)
    monkeypatch.setenv("FUZZY_SM_PROGRESS_INTERVAL", "60")
    with BatchProgress(None, "compare", 2) as batch:
        batch.advance(reused=True)
        batch.advance()
        batch.phase("writing the table")  # takes over "writing the results", begun as the last run finished
        batch.phase("writing the video")
    lines = [re.sub(r"[\d.e+]+ (s|runs/min)\b", r"N \1", line) for line in _lines(capsys)]
    assert lines == ["compare: 1 runs in N s (N runs/min), 1 found done", "compare: writing the table: N s",
                     "compare: writing the video: N s",
                     "compare: runs N s, writing the table N s, writing the video N s; total N s"]
    with BatchProgress(None, "sweep x", 1) as batch:  # no named phase: the writing is one
        batch.advance()
    assert [re.sub(r"[\d.e+]+ (s|runs/min)\b", r"N \1", line) for line in _lines(capsys)][1:] == [
        "compare: writing the results: N s".replace("compare", "sweep x"),
        "sweep x: runs N s, writing the results N s; total N s"]


@pytest.mark.slow  # compiles the closed loop from nothing (tens of seconds)
def test_a_piped_run_on_a_cold_cache_says_it_is_compiling(tmp_path):
    done = piped(tmp_path, "run", tiny(tmp_path), "--out", tmp_path / "a", "--no-video",
                 FUZZY_SM_COMPILE_MIN_STEPS="1", NUMBA_CACHE_DIR=str(tmp_path / "numba"),
                 FUZZY_SM_KERNEL_CACHE=str(tmp_path / "kernels"), FUZZY_SM_PROGRESS_INTERVAL="1")
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    assert "simulating tiny: compiling the closed loop (first run on this machine)" in lines
    assert any(re.fullmatch(rf"tiny: compiled the closed loop in {SECONDS} \(first run on this machine\)", line)
               for line in lines), lines
    assert re.fullmatch(rf"tiny: loading {SECONDS}, compiling {SECONDS}, simulating .*", lines[-1]), lines
