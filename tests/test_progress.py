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
                        r"|all 2 runs done, writing the results, elapsed \d+:\d\d)")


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
    assert all(RUN_LINE.fullmatch(line) or line in ("simulating cartpole_lqr: writing the plot", compiling)
               for line in lines), lines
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
    assert not RunProgress("x", 1.0).quiet
