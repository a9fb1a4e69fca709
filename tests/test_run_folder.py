"""A compact run folder: ``trajectory.csv`` at ``outputs.csv.rate``, the full-rate log in ``log.npz``
(docs/outputs.md, "Outputs"). The bundled 30 s folder's size is checked in test_closed_loop.py."""

import json
import zipfile

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

from fuzzy_sm import runner
from fuzzy_sm.cli import main
from fuzzy_sm.log import GROUPS, OPTIONAL_GROUPS, Log, LogFile, RunResult
from fuzzy_sm.scenario import build, load_scenario
from fuzzy_sm.scenario.schema import CsvConfig


def scenario(tmp_path, csv, duration=0.5, control_period=0.001, name="short"):
    """The bundled HFSMC scenario cut short, without plot or video, with ``outputs.csv: csv``."""
    data = yaml.safe_load((SCENARIOS / "cartpole_hfsmc.yaml").read_text())
    data["simulation"].update(duration=duration, control_period=control_period)
    data["outputs"] = {"video": {"enabled": False}, "plot": False, "csv": csv}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def read_csv(folder):
    return np.genfromtxt(folder / "trajectory.csv", delimiter=",", names=True)


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    """One short run per ``outputs.csv`` choice, each in its own folder."""
    tmp_path = tmp_path_factory.mktemp("csv_rates")
    choices = {"default": True, "full": {"rate": "full"}, "100 Hz": {"rate": 100}, "none": False}
    return {label: runner.run(load_scenario(scenario(tmp_path, csv, name=label.replace(" ", "_"))),
                              tmp_path / label.replace(" ", "_")).out_dir
            for label, csv in choices.items()}


def test_each_rate_keeps_every_kth_logged_sample_from_the_first(folders):
    log = Log.load(folders["full"] / "log.npz")
    assert len(log) == 500
    for label, every in (("default", 20), ("full", 1), ("100 Hz", 10)):
        csv = read_csv(folders[label])
        assert len(csv) == -(-500 // every), label
        np.testing.assert_allclose(csv["t"], np.arange(len(csv)) * every * 0.001, rtol=0, atol=1e-12)
        for name in csv.dtype.names:  # the log's values, to the CSV's 10 significant digits
            np.testing.assert_allclose(csv[name], log[name][::every], rtol=1e-9, atol=1e-300, err_msg=name)
    assert not (folders["none"] / "trajectory.csv").exists()


def test_metrics_and_log_are_those_of_the_full_rate_log_whatever_the_csv_rate(folders, tmp_path):
    first = Log.load(folders["full"] / "log.npz")
    for folder in folders.values():
        assert (folder / "metrics.json").read_bytes() == (folders["full"] / "metrics.json").read_bytes()
        log = Log.load(folder / "log.npz")
        assert all(getattr(log, g).tobytes() == getattr(first, g).tobytes() for g in GROUPS)
    setup = build(load_scenario(scenario(tmp_path, True)))
    recomputed = runner.metrics_document(setup, RunResult(first, "ok"))
    assert recomputed == json.loads((folders["default"] / "metrics.json").read_text())


def test_the_log_is_a_deflated_plain_npz_that_numpy_reads_back_bit_for_bit(folders):
    path = folders["default"] / "log.npz"
    with zipfile.ZipFile(path) as archive:
        assert {i.compress_type for i in archive.infolist()} == {zipfile.ZIP_DEFLATED}
        assert sum(i.compress_size for i in archive.infolist()) < sum(i.file_size for i in archive.infolist())
    ours = Log.load(path)
    with np.load(path) as plain:
        for group in GROUPS:
            if group in OPTIONAL_GROUPS and group not in plain.files:  # width 0: not written
                assert getattr(ours, group).shape == (len(ours), 0)
                continue
            values = plain[group]
            assert values.dtype == np.float64 and values.tobytes() == getattr(ours, group).tobytes(), group


@pytest.mark.parametrize("rows", [1, 7, 333, 8192])
def test_a_lower_rate_picks_the_same_samples_across_block_boundaries(folders, rows):
    streamed = LogFile.open(folders["full"] / "log.npz")
    _, table = streamed.columns()
    for every in (1, 3, 20, 499, 500, 501):
        picked = list(streamed.iter_trajectory(rows=rows, every=every))
        assert np.array_equal(np.concatenate(picked), table[::every]), (rows, every)


def test_the_default_rate_is_50_hz_or_the_nearest_above_it_the_log_allows():
    assert CsvConfig().every(0.001) == 20  # 50 Hz
    assert CsvConfig().every(0.003) == 6  # 55.6 Hz: 50 Hz is not a whole number of 3 ms samples
    assert CsvConfig().every(0.01) == 2 and CsvConfig().every(0.02) == 1 and CsvConfig().every(0.05) == 1
    assert CsvConfig(rate="full").every(0.003) == 1
    assert CsvConfig(rate=100).every(0.001) == 10 and CsvConfig(rate=1000).every(0.001) == 1
    assert CsvConfig(rate="1000/3").every(0.001) == 3  # a constant expression, as every rate of a scenario


@pytest.mark.parametrize(("csv", "field", "expected"), [
    ({"rate": 30}, "outputs.csv.rate", "the log's rate (1000 Hz, 1/simulation.control_period) over a whole number"),
    ({"rate": 2000}, "outputs.csv.rate", "(1000, 500, 250, 200, 100, 50, 20, 10, ...), got 2000"),
    ({"rate": 1e-320}, "outputs.csv.rate", "over a whole number"),
    ({"rate": 0}, "outputs.csv.rate", "expected full (every sample) or a positive rate in Hz, got 0"),
    ({"rate": "fast"}, "outputs.csv.rate", "expected full (every sample) or a positive rate in Hz, got 'fast'"),
    ({"every": 10}, "outputs.csv.every", "unknown key"),
    ("maybe", "outputs.csv", "expected true, false or {rate: <Hz> | full}, got 'maybe'"),
    (None, "outputs.csv", "expected true, false or {rate: <Hz> | full}, got None"),
])
def test_a_bad_rate_is_one_line_naming_the_file_and_the_field(tmp_path, capsys, csv, field, expected):
    path = scenario(tmp_path, csv)
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"{path}: {field}: ") and expected in err[0], err[0]
    assert not (tmp_path / "out").exists()


def test_the_disk_estimate_follows_the_rate(tmp_path, monkeypatch):
    free = 16e6  # between 30 s at 50 Hz (about 14.7 MB with the log) and every sample (about 29.6 MB)
    monkeypatch.setattr(runner, "free_bytes", lambda folder: free)
    runner.check_disk(build(load_scenario(scenario(tmp_path, True, duration=30))), tmp_path)
    with pytest.raises(runner.MachineError, match="log and trajectory.csv"):
        runner.check_disk(build(load_scenario(scenario(tmp_path, {"rate": "full"}, duration=30))), tmp_path)
    runner.check_disk(build(load_scenario(scenario(tmp_path, False, duration=30))), tmp_path)
