"""The wheel carries its models, scenarios and sweeps (fuzzy_sm.bundled); a bundled name runs from any folder.

A wheel holds what setuptools' ``build_py`` writes into its build folder (bdist_wheel
packs that folder). The module's fixture has the setuptools of this environment
build that folder from ``pyproject.toml`` (no network, a second or two), and the
tests run the command line from it, outside the repository, as an installed wheel
runs. ``.ci/run`` builds the real wheel, installs it in a fresh virtual environment
and runs it the same way.
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, cli

import fuzzy_sm
from fuzzy_sm import bundled
from fuzzy_sm.cli import main
from fuzzy_sm.cli.batches import default_reproduction_folder

#: The files of a sweep's published results that the wheel carries (``reproduce`` reads them).
SWEEP_RESULTS = ("results.csv", "summary.md", "sweep.json", "sweep.png")


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    """The wheel's contents, as setuptools builds them from the checkout into a temporary folder."""
    lib = tmp_path_factory.mktemp("wheel") / "lib"
    done = subprocess.run([sys.executable, "-W", "ignore", "-c", "import setuptools; setuptools.setup()", "-q",
                           "build_py", "--build-lib", str(lib)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return lib


def installed(built: Path, *args, cwd: Path) -> subprocess.CompletedProcess:
    """``python -m fuzzy_sm ARGS`` with the built package alone on the path, from ``cwd``."""
    env = dict(os.environ, PYTHONPATH=str(built))
    return subprocess.run([sys.executable, "-m", "fuzzy_sm", *map(str, args)], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=600)


def test_the_wheel_carries_every_module_and_every_bundled_file(built):
    expected = {p.relative_to(ROOT).as_posix() for p in (ROOT / "fuzzy_sm").rglob("*.py")} | {"fuzzy_sm/py.typed"}
    for folder, pattern in (("models", "*.xml"), ("scenarios", "*.yaml"), ("scenarios/tuning", "*.yaml"),
                            ("sweeps", "*.yaml")):
        expected |= {f"fuzzy_sm/bundled/{folder}/{p.name}" for p in (ROOT / folder).glob(pattern)}
    for results in (ROOT / "docs" / "sweeps").iterdir():
        expected |= {f"fuzzy_sm/bundled/docs/sweeps/{results.name}/{name}" for name in SWEEP_RESULTS}
    carried = {p.relative_to(built).as_posix() for p in built.rglob("*") if p.is_file()}
    assert len([f for f in expected if f.startswith("fuzzy_sm/bundled/models/")]) >= 3
    assert not expected - carried, f"pyproject.toml's packages or package-data leave out: {sorted(expected - carried)}"
    assert not carried - expected, f"the wheel carries more than the package and its data: {sorted(carried - expected)}"


@pytest.mark.slow  # 8 s; .ci/wheel runs a bundled name from another folder too
def test_a_bundled_name_runs_from_any_folder_with_the_numbers_of_the_checkout(built, tmp_path):
    # the printed paper-001 scenario diverges at 0.745 s: a real run, and a short one
    done = installed(built, "run", "cartpole_hfsmc_printed", "--no-video", "--out", "wheel_run", cwd=tmp_path)
    assert done.returncode == 3, done.stderr
    assert main(["run", str(ROOT / "scenarios" / "cartpole_hfsmc_printed.yaml"), "--no-video", "--out",
                 str(tmp_path / "checkout_run")]) == 3
    wheel, source = (json.loads((tmp_path / f / "metrics.json").read_text()) for f in ("wheel_run", "checkout_run"))
    assert wheel["status"] == "diverged" and wheel == source
    stamps = [json.loads((tmp_path / f / "run.json").read_text()) for f in ("wheel_run", "checkout_run")]
    assert stamps[0] == stamps[1]  # the same fingerprint and code version: models are hashed by name, not by place


#: Run by the built package, outside the repository: where it finds its files, three commands, and the links
#: between its files (a scenario's sweep link ../sweeps/..., the sweep's ../scenarios/..., its published results).
INSTALLED_SESSION = """
import contextlib, io
from pathlib import Path
from fuzzy_sm import bundled
from fuzzy_sm.cli import main
from fuzzy_sm.reproduce import _sweep_section

print(bundled.folder("scenarios"), bundled.source_checkout())
for command in (["list", "scenarios"], ["list", "papers"], ["validate", "cartpole", "--samples", "50"]):
    with contextlib.redirect_stdout(io.StringIO()) as out:
        code = main(command)
    print("=" * 8, " ".join(command), code, out.getvalue().count(chr(10)), out.getvalue().split())
root = bundled.folder("sweeps").parent
print("=" * 8, *_sweep_section(root / "sweeps/paper000_gamma_w.yaml", root / "docs/sweeps/paper000_gamma_w", root,
                               Path(".")))
from fuzzy_sm.tune import load_space, space_names
space = load_space("arm_vsc")
print("=" * 8, space.path, space.scenario_path(), *space_names())
"""


def test_an_installed_package_finds_its_files_lists_validates_and_keeps_their_links(built, tmp_path):
    done = subprocess.run([sys.executable, "-c", INSTALLED_SESSION], cwd=tmp_path, capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(built)), timeout=300)
    assert done.returncode == 0, done.stderr
    found, scenarios, papers, validate, sweep, spaces = done.stdout.split("=" * 8)
    assert found.split() == [str(built / "fuzzy_sm" / "bundled" / "scenarios"), "None"]
    assert bundled.folder("scenarios") == ROOT / "scenarios" and bundled.source_checkout() == ROOT
    assert scenarios.startswith(" list scenarios 0 ") and all(f"'{n}'" in scenarios for n in bundled.names("scenarios"))
    assert papers.startswith(" list papers 0 ") and all(f"'00{i}'" in papers for i in range(5))
    assert validate.startswith(" validate cartpole --samples 50 0 ") and "FAIL" not in validate
    assert "of 19 design points" in sweep and "not run yet" not in sweep
    wheel = built / "fuzzy_sm" / "bundled"  # fuzzy-sm tune --space NAME finds the wheel's spaces, and their scenarios
    assert spaces.split()[:2] == [str(wheel / "scenarios" / "tuning" / "arm_vsc.yaml"),
                                  str(wheel / "scenarios" / "arm_vsc.yaml")]
    assert spaces.split()[2:] == [p.stem for p in sorted((ROOT / "scenarios" / "tuning").glob("*.yaml"))]


@pytest.mark.slow  # plans 42 runs and redraws the sweep's plot (a few seconds)
def test_a_bundled_sweep_runs_by_name_and_resumes_its_published_results(tmp_path):
    results = tmp_path / "results"
    shutil.copytree(ROOT / "docs" / "sweeps" / "paper000_gamma_w", results)
    done = cli("sweep", "paper000_gamma_w", "--out", results, cwd=tmp_path)
    assert done.returncode == 0 and "ran 0 runs, reused 42" in done.stdout, done.stderr


@pytest.mark.parametrize("command", [("run", "cartpole_hfmsc"), ("compare", "cartpole_hfsmc", "cartpole_hfmsc"),
                                     ("sweep", "cartpole_hfmsc")])
def test_an_unknown_name_is_one_line_listing_the_bundled_names(tmp_path, monkeypatch, capsys, command):
    monkeypatch.chdir(tmp_path)
    assert main(list(command)) == 2
    error = capsys.readouterr().err
    assert len(error.strip().splitlines()) == 1, error
    assert error.startswith("cartpole_hfmsc: no bundled scenario") and "cartpole_hfsmc, " in error
    assert ("sweeps paper000_gamma_w" in error) == (command[0] == "sweep")


def test_a_file_that_exists_wins_over_a_bundled_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "cartpole_hfsmc").write_text((ROOT / "scenarios" / "cartpole_lqr.yaml").read_text())
    assert bundled.resolve("cartpole_hfsmc") == Path("cartpole_hfsmc")
    assert fuzzy_sm.load("cartpole_hfsmc").name == "cartpole_lqr"
    assert bundled.resolve("cartpole_lqr") == ROOT / "scenarios" / "cartpole_lqr.yaml"
    assert bundled.resolve("missing.yaml") == Path("missing.yaml")  # a path: its reader says it is not found


def test_reproduce_rewrites_the_checkout_pages_or_else_writes_here(monkeypatch):
    assert default_reproduction_folder() == ROOT / "docs" / "reproduction"
    monkeypatch.setattr(bundled, "source_checkout", lambda: None)
    assert default_reproduction_folder() == Path("reproduction")
