"""Dependency ranges that cannot pick a broken pair, the lock of the published figures, and doctor's diagnosis.

docs/dependencies.md states the rules these tests hold.
"""

import subprocess
import sys
import tomllib

import pytest
from conftest import ROOT, locked_versions
from packaging.requirements import Requirement
from packaging.version import Version


def declared() -> list[Requirement]:
    """Every requirement of pyproject.toml: the dependencies and every extra's."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    lines = list(project["dependencies"]) + [r for extra in project["optional-dependencies"].values() for r in extra]
    return [Requirement(line) for line in lines]


def test_the_ranges_admit_the_lock():
    pins = locked_versions()
    for requirement in declared():
        name = requirement.name.lower().replace("_", "-")
        assert name in pins, f"{name} is declared but not in requirements/constraints.txt"
        assert requirement.specifier.contains(pins[name], prereleases=True), (name, str(requirement.specifier))


def test_every_range_that_reaches_the_figures_has_an_upper_bound():
    bounded = {"mujoco", "dm-control", "numba", "numpy", "control", "optuna", "imageio-ffmpeg"}
    for requirement in declared():
        if requirement.name.lower() in bounded:
            assert any(spec.operator in ("<", "<=", "==") for spec in requirement.specifier), requirement


def test_the_ranges_exclude_the_pair_known_to_break():
    # dm-control 1.0.52 declares mujoco>=4.0.1 but fails on MuJoCo 4.2.0 (its named indexer reads a renamed field)
    ranges = {r.name.lower(): r.specifier for r in declared()}
    assert not (ranges["dm-control"].contains("1.0.52") and ranges["mujoco"].contains("4.2.0"))


def test_the_lock_has_hashes_and_the_same_pins_as_the_constraints():
    lock, pins = {}, locked_versions()
    current = None
    for line in (ROOT / "requirements" / "lock.txt").read_text().splitlines():
        if "==" in line and not line.startswith((" ", "#")):
            name, _, version = line.split()[0].partition("==")
            current = name.lower().replace("_", "-")
            lock[current] = [version, 0]
        elif line.strip().startswith("--hash=sha256:") and current:
            lock[current][1] += 1
    assert {name: version for name, (version, _) in lock.items()} == pins
    assert all(hashes > 0 for _, hashes in lock.values())


@pytest.fixture
def broken_pair(monkeypatch):
    """dm_control 1.0.52 on MuJoCo 4.2 as it fails: its Physics raises in the named indexer."""
    from dm_control.mujoco import Physics

    from fuzzy_sm.envs import compatibility

    def fails(*args, **kwargs):
        raise AttributeError("'MjModel' object has no attribute 'efm0_L'")

    real = compatibility.installed
    monkeypatch.setattr(Physics, "from_xml_path", classmethod(fails))
    monkeypatch.setattr(compatibility, "installed", lambda name: "1.0.52" if name == "dm-control" else real(name))
    compatibility.dm_control_problem.cache_clear()
    yield
    compatibility.dm_control_problem.cache_clear()


def test_a_broken_pair_is_one_line_with_both_versions_and_the_fix(broken_pair):
    import mujoco

    from fuzzy_sm.envs.compatibility import dm_control_problem

    line = dm_control_problem()
    assert line.startswith(f"dm_control 1.0.52 does not work with MuJoCo {mujoco.__version__} (AttributeError: ")
    assert "efm0_L" in line and "\n" not in line
    assert "pip install 'mujoco>=4.2,<4.3' 'dm-control>=1.0.54,<1.0.55'" in line


def test_envs_load_refuses_a_broken_pair_before_building_anything(broken_pair):
    import fuzzy_sm.envs
    from fuzzy_sm.errors import DependencyError

    with pytest.raises(DependencyError, match=r"^dm_control 1\.0\.52 does not work with MuJoCo") as caught:
        fuzzy_sm.envs.load("cartpole_hfsmc")
    assert caught.value.__context__ is None and caught.value.__cause__ is None  # no dm_control traceback under it


def test_the_installed_pair_works():
    from fuzzy_sm.envs.compatibility import dm_control_problem

    assert dm_control_problem() is None


@pytest.mark.slow  # downloads dm-control 1.0.52 (pure Python, ~40 MB unpacked) into a temporary folder
def test_doctor_and_envs_with_the_real_broken_pair(tmp_path):
    import mujoco

    if Version(mujoco.__version__) < Version("4.2"):
        pytest.skip(f"the pair breaks only with MuJoCo 4.2 or newer (installed: {mujoco.__version__})")
    target = tmp_path / "old"
    got = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target),
                          "dm-control==1.0.52"], capture_output=True, text=True, timeout=600)
    if got.returncode != 0:
        pytest.skip(f"dm-control 1.0.52 cannot be installed here: {got.stderr.strip().splitlines()[-1:]}")
    env = {"PYTHONPATH": f"{target}:{ROOT}", "PATH": "/usr/bin:/bin", "MUJOCO_GL": "egl", "FUZZY_SM_QUIET": "1"}
    doctor = subprocess.run([sys.executable, "-m", "fuzzy_sm", "doctor"], capture_output=True, text=True, env=env,
                            cwd=tmp_path, timeout=300)
    assert doctor.returncode == 1, doctor.stdout + doctor.stderr
    (line,) = [line for line in doctor.stdout.splitlines() if line.startswith("  dm_control no: ")]
    assert f"dm_control 1.0.52 does not work with MuJoCo {mujoco.__version__} (AttributeError" in line
    assert "pip install 'mujoco>=4.2,<4.3' 'dm-control>=1.0.54,<1.0.55'" in line
    assert "Traceback" not in doctor.stdout + doctor.stderr
    envs = subprocess.run([sys.executable, "-c", "import fuzzy_sm.envs; fuzzy_sm.envs.load('cartpole_hfsmc')"],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    last = envs.stderr.strip().splitlines()[-1]
    assert last.startswith("fuzzy_sm.errors.DependencyError: dm_control 1.0.52 does not work with MuJoCo")
    assert "index.py" not in envs.stderr  # dm_control's own traceback is not under it
