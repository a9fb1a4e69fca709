"""`fuzzy-sm compare` under what users and machines do: Ctrl-C, names that climb out, unwritable folders."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml
from conftest import ROOT, SCENARIOS

from fuzzy_sm import runner
from fuzzy_sm.cli import main
from fuzzy_sm.compare import _inside
from fuzzy_sm.scenario import build, load_scenario

CHILD_ENV = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def scenario(tmp_path, bundled, duration, name=None):
    data = yaml.safe_load((SCENARIOS / f"{bundled}.yaml").read_text())
    data["simulation"]["duration"] = duration
    data["name"] = name or bundled
    data.pop("expect", None)
    path = tmp_path / f"{data['name'].replace('/', '_') or 'noname'}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def state_of(path, folder) -> str:
    """``finished`` (reusable), ``unfinished`` (no stamp, or one saying interrupted) or ``LOOKS FINISHED``."""
    if runner.finished(build(load_scenario(path)), folder, False) is not None:
        return "finished"
    stamp = runner.read_stamp(folder)
    return "unfinished" if stamp is None or stamp.get("status") == "interrupted" else "LOOKS FINISHED"


@pytest.mark.slow  # 9-10 s each: a subprocess interrupted and resumed (the engine's own Ctrl-C tests stay)
@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_keeps_the_finished_runs_and_the_same_command_reuses_them(tmp_path, jobs):
    # a short run that finishes first, then two long ones that Ctrl-C stops
    paths = [scenario(tmp_path, "cartpole_lqr", 0.5, "short"), scenario(tmp_path, "cartpole_hsmc", 12.0, "long_a"),
             scenario(tmp_path, "cartpole_lqr", 12.0, "long_b")]  # long enough to outlast a busy machine's signal
    out = tmp_path / "out"
    command = [sys.executable, "-m", "fuzzy_sm", "compare", *map(str, paths), "--out", str(out), "--no-video",
               "--jobs", str(jobs)]
    process = subprocess.Popen(command, cwd=tmp_path, env=CHILD_ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (out / "short" / "run.json").exists():
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole process group
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr, stderr
    states = {p.stem: state_of(p, out / p.stem) for p in paths}
    kept = [name for name, state in states.items() if state == "finished"]
    assert states["short"] == "finished" and "LOOKS FINISHED" not in states.values(), states
    assert f"interrupted; {len(kept)} of 3 runs are finished and kept there" in stderr
    assert "the same command resumes" in stderr
    assert not (out / "comparison.md").exists()
    time.sleep(0.2)
    with pytest.raises(ProcessLookupError):  # no worker outlived it
        os.killpg(process.pid, 0)
    done = subprocess.run(command, cwd=tmp_path, env=CHILD_ENV, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    for name in states:
        assert (f"  {name}: ok (reused)" in done.stdout) == (name in kept), done.stdout
    assert "| status | ok | ok | ok |" in (out / "comparison.md").read_text()


def test_a_run_folder_must_stay_inside_the_output_folder(tmp_path):
    out = tmp_path / "box" / "out"
    assert _inside(out / "a", out) and _inside(out / "a" / "seed_0", out)
    assert not _inside(out / "..", out) and not _inside(out / ".", out) and not _inside(out / ".." / "x", out)
    (tmp_path / "elsewhere").mkdir()
    (out.parent).mkdir(parents=True)
    os.symlink(tmp_path / "elsewhere", out.parent / "link")
    assert not _inside(out.parent / "link", out.parent)  # a link is followed


@pytest.mark.parametrize("name", ["..", "."])
def test_a_scenario_named_to_climb_out_is_refused_before_anything_runs(tmp_path, capsys, name):
    box = tmp_path / "box"
    box.mkdir()
    paths = [scenario(tmp_path, "cartpole_lqr", 0.1, "fine"), scenario(tmp_path, "cartpole_lqr", 0.1, name)]
    code = main(["compare", *map(str, paths), "--out", str(box / "out"), "--no-video"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err  # the schema's refusal, or compare's
    assert sorted(p.name for p in box.iterdir()) in ([], ["out"])  # nothing beside the output folder
    assert not (box / "out" / "fine").exists()  # nothing ran


def test_an_unwritable_out_is_one_line_before_anything_runs(tmp_path, capsys):
    path = scenario(tmp_path, "cartpole_lqr", 0.1)
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder\n")
    for out, reason in ((a_file, "cannot create the folder: File exists"),
                        (a_file / "out", "cannot create the folder: Not a directory")):
        assert main(["compare", str(path), "--out", str(out), "--no-video"]) == 1
        assert capsys.readouterr() == ("", f"{out}: {reason}\n")


def test_a_read_only_out_is_one_line_before_anything_runs(tmp_path, capsys):
    mount = tmp_path / "ro"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m,ro", "tmpfs", str(mount)], capture_output=True)
    if made.returncode != 0:
        pytest.skip("cannot mount a read-only file system here (needs root)")
    try:
        path = scenario(tmp_path, "cartpole_lqr", 0.1)
        assert main(["compare", str(path), "--out", str(mount), "--no-video"]) == 1
        assert capsys.readouterr() == ("", f"{mount}: cannot write there: Read-only file system\n")
    finally:
        subprocess.run(["umount", str(mount)], check=True)


def test_a_run_that_the_runner_reports_interrupted_stops_the_comparison(tmp_path, monkeypatch):
    """The runner may catch Ctrl-C itself and return the partial run with status ``interrupted``."""
    from fuzzy_sm.compare import compare
    from fuzzy_sm.errors import Interrupted

    paths = [scenario(tmp_path, "cartpole_lqr", 0.1, name) for name in ("first", "second", "third")]
    real_run, ran = runner.run, []

    def interrupted_in_the_second(loaded, out_dir=None, **options):
        ran.append(loaded.name)
        outputs = real_run(loaded, out_dir, **options)
        if loaded.name == "second":  # as the runner leaves an interrupted run: its stamp says so
            outputs.result.status = "interrupted"
            stamp = json.loads((outputs.out_dir / "run.json").read_text())
            (outputs.out_dir / "run.json").write_text(json.dumps({**stamp, "status": "interrupted"}))
        return outputs

    monkeypatch.setattr(runner, "run", interrupted_in_the_second)
    with pytest.raises(Interrupted, match=r"interrupted; 1 of 3 runs are finished and kept there.*the same command "
                                          r"resumes"):
        compare([load_scenario(p) for p in paths], tmp_path / "out")
    assert ran == ["first", "second"] and not (tmp_path / "out" / "comparison.md").exists()
