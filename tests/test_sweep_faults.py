"""`fuzzy-sm sweep` under what users and machines do: unstable runs, Ctrl-C, read-only and full disks."""

import csv
import errno
import os
import signal
import subprocess
import sys
import time

import pytest
from conftest import ROOT, SCENARIOS

import fuzzy_sm.sweep as sweeps
from fuzzy_sm.cli import main
from fuzzy_sm.errors import MachineError
from fuzzy_sm.scenario import load_scenario
from fuzzy_sm.sweep import ResultStore, Spec, SweepConfig, plan, run_sweep

#: children run this checkout's package whatever their working directory
CHILD_ENV = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def cartpole(tmp_path, duration):
    text = (SCENARIOS / "cartpole_lqr.yaml").read_text().replace("duration: 30", f"duration: {duration}")
    path = tmp_path / "cartpole_lqr.yaml"
    path.write_text(text)
    return path


def sweep_command(scenario, out, *extra):
    return [sys.executable, "-m", "fuzzy_sm", "sweep", str(scenario), "--out", str(out), *map(str, extra)]


def whole_rows(path):
    """The rows of a results file, checking that every line is a whole row of the header's width."""
    lines = path.read_text().splitlines()
    rows = list(csv.reader(lines))
    assert all(len(row) == len(rows[0]) for row in rows), "a torn row"
    return rows[1:]


def test_runs_that_go_unstable_print_nothing_of_mujoco_and_leave_nothing_in_the_working_directory(tmp_path):
    scenario, cwd, out = cartpole(tmp_path, 0.3), tmp_path / "cwd", tmp_path / "out"
    cwd.mkdir()
    # one chunk: run 0 goes on while run 1 leaves its limits and run 2 makes MuJoCo unstable
    done = subprocess.run(sweep_command(scenario, out, "--vary", "disturbances[0].scale=values(1,50,5000)",
                                        "--chunk", "3"), cwd=cwd, env=CHILD_ENV, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stderr == "" and "WARNING" not in done.stdout and "QACC" not in done.stdout
    assert list(cwd.iterdir()) == []
    assert not list(tmp_path.rglob("MUJOCO_LOG.TXT")) and not (ROOT / "MUJOCO_LOG.TXT").exists()
    rows = {int(r["run"]): r for r in ResultStore(out).rows}
    assert [rows[i]["status"] for i in range(3)] == ["ok", "diverged", "diverged"]
    assert {r["engine"] for r in rows.values()} == {"batch"}
    assert "left its limits" in rows[1]["message"]  # not a warning from the steps after its stop
    assert rows[2]["message"].startswith("MuJoCo became unstable at t = 0.0060 s: Nan, Inf or huge value in QACC")


@pytest.mark.slow  # 9-10 s each: a subprocess interrupted and resumed (the engine's own Ctrl-C tests stay)
@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_keeps_the_finished_chunks_and_the_same_command_finishes_the_sweep(tmp_path, jobs):
    scenario, out = cartpole(tmp_path, 3.0), tmp_path / "out"  # chunks long enough to interrupt on a busy machine
    command = sweep_command(scenario, out, "--runs", "12", "--vary", "plant.pole_mass=uniform(0.03,0.2)",
                            "--chunk", "3", "--jobs", jobs)
    process = subprocess.Popen(command, cwd=tmp_path, env=CHILD_ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    results = out / "results.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not results.exists() or results.read_text().count("\n") < 4):
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole process group
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr, stderr
    kept = whole_rows(results)
    assert 3 <= len(kept) < 12 and len(kept) % 3 == 0
    assert f"interrupted; {len(kept)} of 12 runs are kept" in stderr and "the same command runs the rest" in stderr
    time.sleep(0.2)
    with pytest.raises(ProcessLookupError):  # no worker outlived it
        os.killpg(process.pid, 0)
    done = subprocess.run(command, cwd=tmp_path, env=CHILD_ENV, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"ran {12 - len(kept)} runs, reused {len(kept)}" in done.stdout
    the_plan = plan([load_scenario(scenario)], SweepConfig(vary={"plant.pole_mass": Spec(uniform=(0.03, 0.2))},
                                                           runs=12, chunk=3), "cartpole_lqr")
    alone = {r["run"]: r for r in run_sweep(the_plan, tmp_path / "uninterrupted").rows}
    resumed = {r["run"]: r for r in ResultStore(out).rows}
    assert len(whole_rows(results)) == 12 and resumed == alone  # every run once, with the same values


@pytest.fixture
def read_only_mount(tmp_path):
    """A real read-only file system (chmod does not stop root), or a skip where it cannot be mounted."""
    mount = tmp_path / "ro"
    mount.mkdir()
    try:
        made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m,ro", "tmpfs", str(mount)], capture_output=True)
    except OSError:
        made = None
    if made is None or made.returncode != 0:
        pytest.skip("cannot mount a read-only file system here (needs root)")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=True)


def test_an_unwritable_out_is_one_line_before_anything_runs(tmp_path, read_only_mount, monkeypatch, capsys):
    scenario = cartpole(tmp_path, 0.2)
    monkeypatch.setattr(sweeps.execution, "execute_chunk", None)  # nothing may run
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder\n")
    for out, reason in ((read_only_mount, "cannot write there: Read-only file system"),
                        (read_only_mount / "sweep", "cannot create the folder: Read-only file system"),
                        (a_file, "cannot create the folder: File exists"),
                        (a_file / "sweep", "cannot create the folder: Not a directory")):
        assert main(["sweep", str(scenario), "--out", str(out), "--vary", "plant.pole_mass=values(0.1,0.2)"]) == 1
        assert capsys.readouterr() == ("", f"{out}: {reason}\n")
    assert a_file.read_text() == "not a folder\n"


def test_a_full_disk_leaves_the_results_whole_and_is_one_line(tmp_path, monkeypatch, capsys):
    scenario, out = cartpole(tmp_path, 0.1), tmp_path / "out"
    arguments = ["sweep", str(scenario), "--out", str(out), "--runs", "6", "--vary",
                 "plant.pole_mass=uniform(0.03,0.2)", "--chunk", "2"]
    real_write_all, chunks = sweeps._write_all, []

    def disk_fills_in_the_second_chunk(fd, data):
        chunks.append(data)
        if len(chunks) == 2:
            os.write(fd, data[: len(data) // 2])  # half of it fits
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_write_all(fd, data)

    monkeypatch.setattr(sweeps.store, "_write_all", disk_fills_in_the_second_chunk)
    assert main(arguments) == 1
    stderr = capsys.readouterr().err
    assert stderr == f"{out / 'results.csv'}: cannot save the finished runs: No space left on device\n"
    assert [r[0] for r in whole_rows(out / "results.csv")] == ["0", "1"]  # the first chunk, whole
    monkeypatch.setattr(sweeps.store, "_write_all", real_write_all)  # space again: the same command finishes
    assert main(arguments) == 0
    assert sorted(int(r[0]) for r in whole_rows(out / "results.csv")) == list(range(6))


def test_a_full_disk_while_widening_the_header_keeps_the_old_file(tmp_path, monkeypatch):
    store = ResultStore(tmp_path)
    store.append([{"run": 0, "status": "invalid", "message": "bad mass"}])
    before = (tmp_path / "results.csv").read_bytes()

    def full(fd, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(sweeps.store, "_write_all", full)
    with pytest.raises(MachineError, match="No space left on device"):
        store.append([{"run": 1, "status": "ok", "x": 2.5}])
    assert (tmp_path / "results.csv").read_bytes() == before and not (tmp_path / "results.csv.partial").exists()
    assert ResultStore(tmp_path).done == {0} and store.done == {0}


def test_a_worker_that_fails_with_a_bug_keeps_the_finished_chunks_and_says_so_in_one_line(tmp_path, monkeypatch,
                                                                                          capsys):
    scenario, out = cartpole(tmp_path, 0.1), tmp_path / "out"
    real = sweeps.execute_chunk

    def fails_on_run_2(text, path, rows, nthread=0):
        if any(run == 2 for run, _, _ in rows):
            raise RuntimeError("a bug\nover two lines")
        return real(text, path, rows, nthread)

    monkeypatch.setattr(sweeps.execution, "execute_chunk", fails_on_run_2)
    assert main(["sweep", str(scenario), "--out", str(out), "--runs", "4", "--vary",
                 "plant.pole_mass=uniform(0.03,0.2)", "--chunk", "2"]) == 1
    assert capsys.readouterr().err == (f"sweep stopped: RuntimeError: a bug over two lines; 2 finished runs are kept "
                                       f"in {out / 'results.csv'}, and the same command runs the rest\n")
    assert ResultStore(out).done == {0, 1}
