"""Machine faults and interrupts of `fuzzy-sm run`: each is one line and an exit code, and the
output folder never holds files that contradict each other (docs/reliability.md)."""

import errno
import json
import os
import signal
import subprocess
import sys
import time
from contextlib import contextmanager

import numpy as np
import pytest
import yaml
from conftest import ROOT, SCENARIOS, cli

from fuzzy_sm import runner
from fuzzy_sm.cli import main
from fuzzy_sm.files import PARTIAL_PREFIX
from fuzzy_sm.scenario import build, load_scenario


def variant(tmp_path, source="cartpole_hfsmc", name=None, **changes):
    """A copy of a bundled scenario with top-level sections updated (``simulation={"duration": 1}``)."""
    data = yaml.safe_load((SCENARIOS / f"{source}.yaml").read_text())
    for key, value in changes.items():
        data[key] = {**data[key], **value} if isinstance(value, dict) and isinstance(data.get(key), dict) else value
    if name:
        data["name"] = name
    data.setdefault("outputs", {})
    data["outputs"] = {"plot": False, "video": {"enabled": False}, **data["outputs"]}
    path = tmp_path / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run_cli(capsys, *args):
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, [line for line in captured.err.splitlines() if line.strip()]


@contextmanager
def mounted_tmpfs(folder, options):
    folder.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def no_partial_files(folder):
    return not [p for p in folder.rglob("*") if p.name.startswith(PARTIAL_PREFIX)]


# --- the output folder ---------------------------------------------------------------
def test_an_existing_file_or_a_path_under_a_file_is_one_line_exit_1(tmp_path, capsys):
    scenario = variant(tmp_path, simulation={"duration": 0.05})
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    for out in (blocker, blocker / "below"):
        code, err = run_cli(capsys, "run", scenario, "--out", out)
        assert code == 1 and len(err) == 1, err
        assert str(out) in err[0] and "Traceback" not in err[0]
    assert blocker.read_text() == "not a folder"


def test_a_read_only_folder_fails_before_the_simulation(tmp_path, capsys, monkeypatch):
    scenario = variant(tmp_path, simulation={"duration": 30})
    with mounted_tmpfs(tmp_path / "ro", "size=1m,ro") as folder:
        simulated = []
        monkeypatch.setattr("fuzzy_sm.engine.loop.ClosedLoop.run", lambda *a, **k: simulated.append(1))
        code, err = run_cli(capsys, "run", scenario, "--out", folder / "out")
        assert code == 1 and len(err) == 1, err
        assert "Read-only file system" in err[0] and str(folder / "out") in err[0]
        assert not simulated


def test_a_disk_too_small_for_the_run_is_refused_before_it_starts(tmp_path, capsys):
    scenario = variant(tmp_path, simulation={"duration": 30})
    with mounted_tmpfs(tmp_path / "small", "size=1m") as folder:
        started = time.perf_counter()
        code, err = run_cli(capsys, "run", scenario, "--out", folder / "out")
        assert code == 1 and len(err) == 1, err
        assert "of disk" in err[0] and "free" in err[0]
        assert time.perf_counter() - started < 20  # refused, not simulated for 30 s
        assert sorted(p.name for p in (folder / "out").iterdir()) == []


def test_disk_full_while_writing_leaves_no_stamp_and_no_cut_file(tmp_path, capsys, monkeypatch):
    scenario = variant(tmp_path, simulation={"duration": 0.5})

    def savetxt_then_full(stream, *args, **kwargs):  # the disk fills up in the middle of a row
        stream.write("0.001,0.0")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("fuzzy_sm.runner.np.savetxt", savetxt_then_full)
    out = tmp_path / "out"
    code, err = run_cli(capsys, "run", scenario, "--out", out)
    assert code == 1 and len(err) == 1, err
    assert "No space left on device" in err[0] and "trajectory.csv" in err[0]
    files = sorted(p.name for p in out.iterdir())
    assert "run.json" not in files and "trajectory.csv" not in files, files  # visibly incomplete, nothing cut
    assert no_partial_files(out)
    assert runner.finished(build(load_scenario(scenario)), out, video=False) is None


def test_a_folder_of_another_scenario_is_refused_unless_forced(tmp_path, capsys):
    first = variant(tmp_path, name="first", simulation={"duration": 0.05})
    second = variant(tmp_path, name="second", simulation={"duration": 0.05}, outputs={"csv": False})
    out = tmp_path / "out"
    assert run_cli(capsys, "run", first, "--out", out)[0] == 0
    (out / "notes.txt").write_text("the user's own file")
    code, err = run_cli(capsys, "run", second, "--out", out)
    assert code == 2 and len(err) == 1 and "'first'" in err[0] and "--force" in err[0], err
    assert json.loads((out / "run.json").read_text())["scenario"] == "first"  # untouched
    code, err = run_cli(capsys, "run", second, "--out", out, "--force")
    assert code == 0, err
    files = sorted(p.name for p in out.iterdir())
    assert "trajectory.csv" not in files, files  # the first run's, which would contradict the second's
    assert json.loads((out / "metrics.json").read_text())["scenario"] == "second"
    assert (out / "notes.txt").read_text() == "the user's own file"  # only run files are removed


def test_a_rerun_of_the_same_scenario_removes_its_stale_files(tmp_path, capsys):
    out = tmp_path / "out"
    assert run_cli(capsys, "run", variant(tmp_path, simulation={"duration": 0.05}), "--out", out)[0] == 0
    assert (out / "trajectory.csv").is_file()
    again = variant(tmp_path, simulation={"duration": 0.05}, outputs={"csv": False})
    assert run_cli(capsys, "run", again, "--out", out)[0] == 0
    assert not (out / "trajectory.csv").exists()


@pytest.mark.parametrize("damage", ["truncate", "garbage", "delete"])
def test_a_damaged_log_means_not_finished_never_a_traceback(tmp_path, capsys, damage):
    scenario = variant(tmp_path, simulation={"duration": 0.2})
    out = tmp_path / "out"
    assert run_cli(capsys, "run", scenario, "--out", out)[0] == 0
    setup = build(load_scenario(scenario))
    assert runner.finished(setup, out, video=False) is not None
    log = out / "log.npz"
    if damage == "truncate":
        log.write_bytes(log.read_bytes()[: log.stat().st_size // 2])
    elif damage == "garbage":
        raw = bytearray(log.read_bytes())
        raw[200:400] = bytes(200)
        log.write_bytes(bytes(raw))
    else:
        log.unlink()
    assert runner.finished(setup, out, video=False) is None


# --- results that end early -------------------------------------------------------------
def test_a_schedule_leaving_the_domain_ends_the_run_as_invalid(tmp_path, capsys):
    scenario = variant(tmp_path, "arm_afsmc", simulation={"duration": 0.3}, variations=[
        {"parameter": "link2_mass", "value": {"type": "random_steps", "low": -1.0, "high": 0.5, "period": 0.05}}])
    out = tmp_path / "out"
    code, err = run_cli(capsys, "run", scenario, "--out", out)
    assert code == 3 and len(err) == 1 and "left its model's domain" in err[0] and "link2_mass" in err[0], err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "invalid" and 0 <= metrics["stopped_at"] < 0.3 and "link2_mass" in metrics["message"]
    assert json.loads((out / "run.json").read_text())["status"] == "invalid"
    assert (out / "trajectory.csv").is_file() and no_partial_files(out)


def test_a_streamed_log_gives_the_metrics_of_the_same_log_in_memory(tmp_path):
    setup = build(load_scenario(variant(tmp_path, simulation={"duration": 2.0})))
    in_memory = setup.loop.run()
    streamed = setup.loop.run(log_folder=tmp_path / "log")
    assert len(streamed.log) == len(in_memory.log) == 2000
    for group in ("t", "x", "reference", "u", "disturbance", "signals", "qpos"):
        assert np.array_equal(getattr(streamed.log, group), getattr(in_memory.log, group)), group
    assert runner.metrics_document(setup, streamed) == runner.metrics_document(setup, in_memory)
    names, values = in_memory.log.columns()
    assert np.array_equal(np.concatenate(list(streamed.log.iter_trajectory(rows=333))), values)


# --- Ctrl-C ------------------------------------------------------------------------------
@pytest.mark.parametrize("signal_name", ["SIGINT", pytest.param("SIGTERM", marks=pytest.mark.slow),
                                         pytest.param("SIGHUP", marks=pytest.mark.slow)])
def test_ctrl_c_during_a_run_keeps_the_partial_run_and_exits_130(tmp_path, signal_name):
    """Ctrl-C, and SIGTERM and SIGHUP as Ctrl-C (fuzzy_sm.stops): the partial run kept, exit 128 + signal."""
    number = getattr(signal, signal_name)
    # 300 s: with the compiled laws a 30 s run can end before a busy machine delivers the signal
    scenario = variant(tmp_path, simulation={"duration": 300}, outputs={"plot": True})
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "fuzzy_sm", "run", str(scenario), "--out", str(out)],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    deadline = time.monotonic() + 60
    times = out / f"{PARTIAL_PREFIX}log" / "t.f64"
    # The run has recorded its first block of rows: the log's folder appears before the loop is
    # loaded or compiled, which takes seconds on a cold cache.
    while not (times.exists() and times.stat().st_size > 0):
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.05)
    os.killpg(process.pid, number)  # as a terminal's Ctrl-C does (a scheduler's SIGTERM, a closed terminal's SIGHUP)
    _, stderr = process.communicate(timeout=60)
    lines = [line for line in stderr.splitlines() if line.strip()]
    said = "interrupted at t =" if number == signal.SIGINT else f"interrupted ({signal_name}) at t ="
    assert process.returncode == 128 + number and len(lines) == 1 and said in lines[0], stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and 0 < metrics["simulated_time"] < 300
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) - 1 == -(-round(metrics["simulated_time"] / 0.001) // 20)  # every 20th sample: 50 Hz
    assert not (out / "plot.png").exists() and not (out / "video.mp4").exists()
    assert no_partial_files(out) and sorted(p.name for p in tmp_path.iterdir()) == ["cartpole_hfsmc.yaml", "out"]
    assert runner.finished(build(load_scenario(scenario)), out, video=False) is None


# --- memory flat in the duration ---------------------------------------------------------
def peak_rss_kb(*args):
    """Peak resident memory of `fuzzy-sm` run in a fresh child process."""
    code = ("import resource, subprocess, sys; done = subprocess.run(sys.argv[1:], capture_output=True); "
            "print(done.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    done = subprocess.run([sys.executable, "-c", code, sys.executable, "-m", "fuzzy_sm", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, check=True)
    returncode, peak = map(int, done.stdout.split())
    assert returncode == 0
    return peak


@pytest.mark.slow
def test_a_300_s_run_needs_about_the_memory_of_a_30_s_run(tmp_path):
    short = variant(tmp_path, name="short", simulation={"duration": 30}, outputs={"plot": True})
    long = variant(tmp_path, name="long", simulation={"duration": 300}, outputs={"plot": True})
    peaks = [peak_rss_kb("run", path, "--out", tmp_path / path.stem, "--no-video") for path in (short, long)]
    assert peaks[1] <= 1.3 * peaks[0], peaks
    first = runner.LogFile.open(tmp_path / "short" / "log.npz")
    longer = runner.LogFile.open(tmp_path / "long" / "log.npz")
    for name in ("x1", "x3", "u", "S"):
        assert np.array_equal(longer[name][: len(first)], first[name]), name


#: The peak of a 3000 s run over that of a 30 s run that the slow test below allows. Measured 1.36-1.43 (389-405 MB
#: over 283-287 MB, cartpole_hfsmc, --no-video, 2-core machine, three runs); what remains is high_frequency_fraction's one whole-column
#: FFT of the control (the column, its centred copy, the spectrum and pocketfft's plan and work: about 5 columns of
#: 24 MB at 3,000,000 samples), which no blockwise form computes with the same bits (docs/reliability.md).
HOURS_RATIO = 1.5


@pytest.mark.slow
def test_a_3000_s_run_needs_about_the_memory_of_a_30_s_run(tmp_path):
    """Every stage after the loop (metrics, trajectory, plot, phase portrait, log.npz) streams or works a block
    at a time: a run 100 times longer adds only the FFT's columns (about 2 minutes on 2 cores)."""
    short = variant(tmp_path, name="short", simulation={"duration": 30}, outputs={"plot": True})
    long = variant(tmp_path, name="long", simulation={"duration": 3000}, outputs={"plot": True})
    peaks = [peak_rss_kb("run", path, "--out", tmp_path / path.stem, "--no-video") for path in (short, long)]
    assert peaks[1] <= HOURS_RATIO * peaks[0], peaks
    first = json.loads((tmp_path / "short" / "metrics.json").read_text())
    assert json.loads((tmp_path / "long" / "metrics.json").read_text())["status"] == first["status"] == "ok"


def test_cli_prints_no_traceback_for_a_missing_scenario():
    done = cli("run", "no_such_scenario.yaml")
    assert done.returncode == 2 and "Traceback" not in done.stderr


def test_a_path_no_file_system_takes_is_one_line(tmp_path, capsys):
    scenario = variant(tmp_path, simulation={"duration": 0.05})
    for args in (["--out", "a\x00b"], ["--plugin", "x\x00.py"]):
        code, err = run_cli(capsys, "run", scenario, *args)
        assert code == 2 and len(err) == 1 and "embedded null byte" in err[0], err


def test_writers_of_a_shared_file_at_once_each_use_their_own_temporary(tmp_path):
    """A kernel cache that a sweep's workers fill together: the same file written by many threads at
    once ends whole, and no writer fails (one temporary name for all made the renames race)."""
    import threading

    from fuzzy_sm.files import write_text

    path, failures = tmp_path / "kernel.py", []

    def write(i):
        for _ in range(200):
            try:
                write_text(path, "x = 1\n" * 100, shared=True)
            except Exception as err:  # noqa: BLE001 -- any failure is the test's finding
                failures.append(err)

    threads = [threading.Thread(target=write, args=(i,)) for i in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert failures == []
    assert path.read_text() == "x = 1\n" * 100
    assert [p.name for p in tmp_path.iterdir()] == ["kernel.py"]
