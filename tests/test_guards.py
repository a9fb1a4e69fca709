"""Issue 28's guards: one writer per folder, SIGTERM and SIGHUP as Ctrl-C, bounded YAML input, sweeps in run
order whatever ``--jobs``, no traceback from non-object JSON or a failing output stage, MuJoCo's warnings kept
in the run (docs/reliability.md lists each guarantee with its test)."""

import json
import os
import signal
import subprocess
import sys
import time
from contextlib import contextmanager

import pytest
import yaml
from conftest import ROOT, SCENARIOS

from fuzzy_sm import runner, stops, yaml_input
from fuzzy_sm.cli import main
from fuzzy_sm.errors import InputError
from fuzzy_sm.locks import LOCK_NAME, FolderInUse, folder_lock
from fuzzy_sm.provenance import read_stamp
from fuzzy_sm.scenario import ScenarioError, build, load_scenario, load_scenario_text


def variant(tmp_path, source="cartpole_lqr", name=None, **changes):
    """A copy of a bundled scenario with sections updated, no plot or video unless asked."""
    data = yaml.safe_load((SCENARIOS / f"{source}.yaml").read_text())
    for key, value in changes.items():
        data[key] = {**data[key], **value} if isinstance(value, dict) and isinstance(data.get(key), dict) else value
    data["name"] = name or data["name"]
    data["outputs"] = {"plot": False, "video": {"enabled": False}, **(data.get("outputs") or {})}
    path = tmp_path / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run_cli(capsys, *args):
    code = main([str(a) for a in args])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return code, err


# --- one writer per folder ----------------------------------------------------------
HOLD = ("import fcntl, os, sys, time\n"
        "fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT)\n"
        "fcntl.flock(fd, fcntl.LOCK_EX)\n"
        "os.write(fd, f'{os.getpid()} fuzzy-sm run other\\n'.encode())\n"
        "print('held', flush=True)\n"
        "time.sleep(120)\n")


@contextmanager
def held_by_another_process(folder):
    """``folder``'s lock held by a child process as a running ``fuzzy-sm run`` holds it."""
    folder.mkdir(parents=True, exist_ok=True)
    child = subprocess.Popen([sys.executable, "-c", HOLD, str(folder / LOCK_NAME)], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "held"
        yield child
    finally:
        child.kill()
        child.wait()


def test_a_second_writer_is_refused_naming_the_holder_and_a_dead_holders_lock_is_taken_over(tmp_path):
    folder = tmp_path / "out"
    with held_by_another_process(folder) as child:
        with pytest.raises(FolderInUse, match=rf"^{folder}: in use by process {child.pid} \(fuzzy-sm run other\)"):
            with folder_lock(folder):
                pass
    assert (folder / LOCK_NAME).read_text().startswith(f"{child.pid} ")  # a dead process's file stays behind
    with folder_lock(folder, "fuzzy-sm run mine"):  # ... and is taken over: the kernel freed its lock
        assert (folder / LOCK_NAME).read_text() == f"{os.getpid()} fuzzy-sm run mine\n"
        with folder_lock(folder):  # re-entrant within a process (a comparison's own runs)
            pass
        assert (folder / LOCK_NAME).exists()
    assert not (folder / LOCK_NAME).exists()  # the holder removes it when done


def test_a_run_into_a_folder_another_process_writes_changes_nothing_and_exits_2(tmp_path, capsys):
    scenario = variant(tmp_path, simulation={"duration": 0.05})
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text('{"the other run": "writing"}')
    with held_by_another_process(out) as child:
        with pytest.raises(FolderInUse):
            runner.run(load_scenario(scenario), out, video=False)
        code, err = run_cli(capsys, "run", scenario, "--out", out, "--seed", 2)
    assert code == 2 and len(err) == 1 and f"in use by process {child.pid}" in err[0], err
    assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME, "metrics.json"]
    assert (out / "metrics.json").read_text() == '{"the other run": "writing"}'


@pytest.mark.slow  # two CLI runs (about 20 s)
def test_two_runs_into_one_folder_at_once_leave_one_complete_folder_and_one_refusal(tmp_path):
    # The first run must still hold its folder when the second has started (a few seconds of imports): 200 s on
    # the Python path take several seconds on any machine, where 10 s compiled were over before it (a CI run).
    scenario = variant(tmp_path, simulation={"duration": 200})
    out = tmp_path / "runs" / "cartpole_lqr"  # the default folder of both: runs/<name>/
    command = [sys.executable, "-m", "fuzzy_sm", "run", str(scenario), "--no-video"]
    env = dict(os.environ, PYTHONPATH=str(ROOT), FUZZY_SM_COMPILE_MIN_STEPS=str(10**12))
    first = subprocess.Popen(command + ["--seed", "1"], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (out / LOCK_NAME).exists():
        assert first.poll() is None and time.monotonic() < deadline, first.communicate()
        time.sleep(0.02)
    second = subprocess.run(command + ["--seed", "2"], cwd=tmp_path, env=env, capture_output=True, text=True)
    first.communicate(timeout=300)
    lines = second.stderr.strip().splitlines()
    assert second.returncode == 2 and len(lines) == 1 and f"in use by process {first.pid}" in lines[0], lines
    assert first.returncode == 0
    stamp = json.loads((out / "run.json").read_text())
    assert stamp["seed"] == 1 and stamp["status"] == "ok"
    assert json.loads((out / "metrics.json").read_text())["seed"] == 1
    assert runner.finished(build(load_scenario(scenario, seed=1)), out, video=False, seed=1) is not None
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no lock, no partial file left


# --- SIGTERM and SIGHUP as Ctrl-C -------------------------------------------------
@pytest.fixture
def stop_handlers(monkeypatch):
    saved = {number: signal.getsignal(number) for number in stops.STOP_SIGNALS}
    monkeypatch.setattr(stops, "_received", [])
    yield
    for number, handler in saved.items():
        signal.signal(number, handler)


def test_sigterm_and_sighup_stop_as_ctrl_c_and_set_the_exit_code(stop_handlers):
    assert stops.exit_code() == 130
    with stops.stop_on_signals():
        for number in (signal.SIGTERM, signal.SIGHUP):
            with pytest.raises(KeyboardInterrupt):
                signal.raise_signal(number)
            assert stops.exit_code() == 128 + number and stops.described() == f" ({signal.Signals(number).name})"
    assert signal.getsignal(signal.SIGTERM) is not stops._raise_interrupt  # restored for a caller in Python
    with stops.stop_on_signals(), pytest.raises(KeyboardInterrupt):  # held while results are saved, then acted on
        with stops.deferred():
            signal.raise_signal(signal.SIGTERM)
            saved = True
    assert saved


# --- bounded YAML input -------------------------------------------------------------
def many_nodes(n: int) -> str:
    return "name: wide\nplant: {model: cartpole}\nitems: [" + ",".join(["0"] * n) + "]\n"


BILLION_LAUGHS = "a: &a [1,2,3,4,5,6,7,8,9,0]\n" + "".join(
    f"{x}: &{x} [{', '.join([f'*{p}'] * 10)}]\n" for p, x in zip("abcdefgh", "bcdefghi"))
DEEP = "name: deep\nx: " + "[" * 150 + "]" * 150 + "\n"


def test_a_20_mb_scenario_is_refused_in_a_second_before_it_is_read(tmp_path, capsys):
    path = tmp_path / "huge.yaml"
    with path.open("w") as handle:
        handle.write(many_nodes(0))
        handle.write("pad: [" + "0," * 10_000_000 + "0]\n")  # 20 MB, 10M items
    started = time.perf_counter()
    with pytest.raises(ScenarioError, match=r"huge.yaml: yaml: the file is 20 MB; YAML input is limited to 1 MB$"):
        load_scenario(path)
    code, err = run_cli(capsys, "run", path, "--out", tmp_path / "out")
    assert time.perf_counter() - started <= 1.0
    assert code == 2 and len(err) == 1 and "limited to 1 MB" in err[0] and not (tmp_path / "out").exists()


SHAPES = [(many_nodes(300_000), "more than 100,000 nodes"),  # 0.9 MB: under the size limit
          (BILLION_LAUGHS, "more than 100,000 nodes (counting what aliases stand for)"),
          (DEEP, "nested deeper than 100 lists and mappings")]


@pytest.mark.parametrize("loader, text, message", [
    *[("C", *shape) for shape in SHAPES],
    pytest.param("Python", *SHAPES[0], marks=pytest.mark.slow),  # 3.5 s: the pure-Python scanner
    *[("Python", *shape) for shape in SHAPES[1:]],
])
def test_many_nodes_aliases_and_depth_are_refused_alike_by_either_loader(monkeypatch, loader, text, message):
    if loader == "Python":
        monkeypatch.setattr(yaml_input, "SafeLoader", yaml.SafeLoader)
    elif not yaml.__with_libyaml__:
        pytest.skip("PyYAML without libyaml")
    started = time.perf_counter()
    with pytest.raises(ScenarioError) as caught:
        load_scenario_text(text, "big.yaml")
    assert time.perf_counter() - started < 1.0 or loader == "Python"
    assert str(caught.value).startswith("big.yaml: yaml: at line ") and message in str(caught.value)
    assert "\n" not in str(caught.value)


def test_every_bundled_yaml_file_is_within_the_limits():
    for path in sorted(ROOT.glob("scenarios/**/*.yaml")) + sorted(ROOT.glob("sweeps/**/*.yaml")):
        assert yaml_input.safe_load(yaml_input.read_text(path)) == yaml.safe_load(path.read_text()), path


def test_sweep_ladder_and_tuning_files_are_bounded_too(tmp_path):
    from fuzzy_sm.ladder import load_ladder
    from fuzzy_sm.sweep import load_sweep_file
    from fuzzy_sm.tune import load_space

    big = tmp_path / "big.yaml"
    big.write_text("name: big\npad: '" + "x" * 2_000_000 + "'\n")
    wide = tmp_path / "wide.yaml"
    wide.write_text(many_nodes(200_000))
    for load in (load_sweep_file, load_ladder, load_space):
        for path, said in ((big, "the file is 2 MB"), (wide, "more than 100,000 nodes")):
            with pytest.raises(InputError) as caught:
                load(path)
            assert str(caught.value).startswith(f"{path}: yaml: ") and said in str(caught.value), (load, caught)


# --- sweeps in run order ----------------------------------------------------------------
def test_results_come_out_in_run_order_whatever_order_the_chunks_finished_in(tmp_path):
    from fuzzy_sm.sweep import ResultStore

    chunks = [[{"run": 0, "status": "ok", "x": 1.5, "y": None}, {"run": 1, "status": "ok", "x": 2.5, "y": 1}],
              [{"run": 2, "status": "invalid", "message": "bad mass"}, {"run": 3, "status": "ok", "x": 4.5, "y": 2}]]
    written = []
    for name, order in (("in_order", chunks), ("reversed", chunks[::-1])):
        (tmp_path / name).mkdir()
        store = ResultStore(tmp_path / name)
        for chunk in order:
            store.append(chunk)
        store.put_in_run_order()
        written.append((tmp_path / name / "results.csv").read_bytes())
        assert ResultStore(tmp_path / name).done == {0, 1, 2, 3}
    assert written[0] == written[1]
    assert written[0].decode().splitlines()[:2] == ["run,status,x,y,message", "0,ok,1.5,,"]


def _chunk_slower_for_earlier_runs(text, path, rows, nthread=0):
    from fuzzy_sm.sweep import execute_chunk

    time.sleep(0.3 * (3 - min(run for run, _, _ in rows) // 2) / 3)  # chunk 0 finishes last
    return execute_chunk(text, path, rows, nthread)


@pytest.mark.slow  # three sweeps, two of them in worker processes (6 s)
def test_a_parallel_sweep_writes_the_bytes_of_a_serial_one(tmp_path, monkeypatch):
    import fuzzy_sm.sweep as sweeps
    from fuzzy_sm.sweep import Spec, SweepConfig, plan, run_sweep

    scenario = load_scenario(variant(tmp_path, simulation={"duration": 0.05}))
    the_plan = plan([scenario], SweepConfig(vary={"plant.pole_mass": Spec(uniform=(0.03, 0.2))}, runs=6, chunk=2),
                    "order")
    monkeypatch.setattr(sweeps.execution, "execute_chunk", _chunk_slower_for_earlier_runs)  # the workers are forked
    files = []
    for n, jobs in enumerate((1, 2, 2)):
        run_sweep(the_plan, tmp_path / f"sweep{n}", jobs=jobs)
        files.append((tmp_path / f"sweep{n}" / "results.csv").read_bytes())
    assert files[0] == files[1] == files[2]
    assert [line.split(",")[0] for line in files[0].decode().splitlines()[1:]] == [str(i) for i in range(6)]


# --- no traceback left ------------------------------------------------------------
@pytest.mark.parametrize("text", ["[1]", "null", '"ok"', "3", "[" * 100_000 + "]" * 100_000])
def test_a_run_json_that_is_not_an_object_means_not_finished(tmp_path, text):
    (tmp_path / "run.json").write_text(text)
    assert read_stamp(tmp_path) is None and runner.folder_owner(tmp_path) is None


@pytest.mark.slow  # a run and a comparison (7 s)
def test_run_and_compare_over_a_non_object_run_json_rerun_it(tmp_path, capsys):
    scenario = variant(tmp_path, simulation={"duration": 0.05})
    for command, folder in (("run", tmp_path / "out"), ("compare", tmp_path / "cmp" / "cartpole_lqr")):
        folder.mkdir(parents=True)
        (folder / "scenario.yaml").write_text(scenario.read_text())  # an earlier run of it, whose stamp is damaged
        (folder / "run.json").write_text("[1]")
        args = [command, scenario, "--out", tmp_path / ("out" if command == "run" else "cmp"), "--no-video"]
        code, err = run_cli(capsys, *args)
        assert code == 0 and not err, (command, err)
        assert json.loads((folder / "run.json").read_text())["status"] == "ok"


def test_a_failing_plot_keeps_every_other_output_and_says_which_stage_failed(tmp_path, capsys, monkeypatch):
    import fuzzy_sm.plots as plots

    def broken(*args, **kwargs):
        raise OverflowError("cannot convert float infinity\nto integer")

    monkeypatch.setattr(plots, "plot_run", broken)
    scenario = variant(tmp_path, simulation={"duration": 0.05}, outputs={"plot": True})
    out = tmp_path / "out"
    code, err = run_cli(capsys, "run", scenario, "--out", out, "--no-video")
    assert code == 1 and len(err) == 1 and "the plot stage failed (OverflowError: cannot convert" in err[0], err
    stamp = json.loads((out / "run.json").read_text())
    assert stamp["status"] == "ok" and "OverflowError" in stamp["failed_stages"]["plot"]
    assert {p.name for p in out.iterdir()} == {"scenario.yaml", "metrics.json", "trajectory.csv", "phase.png",
                                               "log.npz", "run.json"}


@pytest.mark.slow  # the TET2FNN's build and two figures (5 s)
def test_a_run_that_blows_up_to_1e308_still_gets_its_plot(tmp_path, capsys):
    data = yaml.safe_load((SCENARIOS / "dip_tet2fnn.yaml").read_text())
    initial = data["initial_state"]
    initial[5] = -1e308
    scenario = variant(tmp_path, "dip_tet2fnn", simulation={"duration": 0.05}, initial_state=initial,
                       outputs={"plot": True})
    out = tmp_path / "out"
    code, err = run_cli(capsys, "run", scenario, "--out", out, "--no-video")
    assert code == 3 and len(err) == 1 and "diverged" in err[0], err
    stamp = json.loads((out / "run.json").read_text())
    assert stamp["status"] == "diverged" and "failed_stages" not in stamp
    assert (out / "plot.png").is_file() and (out / "phase.png").is_file()


def test_an_overlong_package_model_name_is_one_line_naming_plant_model(tmp_path):
    pytest.importorskip("gymnasium")
    data = yaml.safe_load((SCENARIOS / "std_gym_reacher_smc.yaml").read_text())
    data["plant"]["model"] = {"gymnasium": "a" * 300}
    with pytest.raises(InputError) as caught:
        build(load_scenario_text(yaml.safe_dump(data), "long.yaml"))
    text = str(caught.value)
    assert text.startswith("long.yaml: plant.model") and "(300 characters)" in text and len(text) < 500, text


# --- MuJoCo's messages ---------------------------------------------------------------
def test_mujoco_warnings_go_to_the_run_not_to_a_log_file_in_the_working_directory(tmp_path, capsys, monkeypatch):
    data = yaml.safe_load((SCENARIOS / "continuum_vsc_noiseless.yaml").read_text())
    data["initial_state"][1] = 1e12  # "Inertia matrix is too close to singular", before the first step
    scenario = variant(tmp_path, "continuum_vsc_noiseless", simulation={"duration": 0.01},
                       initial_state=data["initial_state"])
    monkeypatch.chdir(tmp_path)
    code, err = run_cli(capsys, "run", scenario, "--out", tmp_path / "out")
    assert code == 3 and not (tmp_path / "MUJOCO_LOG.TXT").exists()
    warnings = json.loads((tmp_path / "out" / "run.json").read_text())["mujoco_warnings"]
    assert any(w.startswith("Inertia matrix is too close to singular") for w in warnings), warnings
    assert any("MuJoCo warned: Inertia matrix" in line for line in err) and len(err) == 2, err
