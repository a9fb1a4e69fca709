"""A seeded fuzzer of scenario files: nothing a user types makes ``fuzzy-sm run`` print a traceback or hang.

Every case takes one bundled scenario (``scenarios/*.yaml``), shortens it to a few
control periods, and applies one to three random mutations at random places of
its parsed YAML tree: a key deleted, a value retyped (string, number, list,
mapping, boolean, null), extreme numbers (``1e308``, ``1e-320``, 400-digit
integers), ``.inf`` and ``.nan``, huge and tiny sizes and counts, long strings
(names, model paths, ``rms_of`` paths), expressions nested a thousand deep,
unicode, and expressions that try to run code (``__import__``, attributes,
lambdas, ``9**9**9``). Each case runs in-process exactly as the command line
does, ``fuzzy_sm.cli.main(["run", FILE, "--out", DIR, "--no-video"])``, in its
own temporary folder, and passes when

* it is a valid run (exit 0, or 3 for a run that diverged or left its domain), or
  a one-line input error (exit 2, one stderr line naming the file, no traceback);
* no exception escapes ``main``, no warning is emitted, and exit 1 never happens;
* no file appears outside the case's folder (no ``PWNED`` anywhere, the current
  directory and the repository's ``scenarios/`` and ``models/`` are unchanged);
* it takes at most a few seconds.

The default suite runs 150 cases; ``pytest -m slow`` runs 5,150 more. A failing
case is named by its seed, and its message prints the mutations.

Four more classes (issue 28), each seeded the same way:

* **oversized and many-node files**: wide lists, deep nesting, alias bombs, long
  scalars and many keys, up to 20 MB, put into a scenario; loading it must give the
  scenario or one line, within a second (``test_fuzz_shapes``);
* **non-object JSON read back**: every JSON file the tools read from a folder
  (``run.json``, ``sweep.json``, ``ladder.json``, ``tuned.json``) holding a value of
  another type, deep nesting, huge numbers or bytes that are not JSON, must read as
  "not ours / not finished", never raise (``test_fuzz_json``);
* **concurrent writers** (slow): two or three ``fuzzy-sm run`` at random offsets into
  one folder: each finishes or is refused in one line, and the folder ends whole,
  stamped by one of the runs that finished (``test_fuzz_concurrent_writers``);
* **signals at random instants** (slow): SIGINT, SIGTERM or SIGHUP at a random moment
  of a run: it finishes, or stops with 128 + signal and one line, and the folder never
  lies (``test_fuzz_signals``).
"""

from __future__ import annotations

import copy
import io
import json
import math
import os
import random
import signal
import subprocess
import sys
import time
import warnings
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
import yaml

import fuzzy_sm.runner  # noqa: F401 -- `import fuzzy_sm` is lazy: the engine imported here, not in a case's time
from fuzzy_sm import cli

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = {p.name: yaml.safe_load(p.read_text()) for p in sorted((ROOT / "scenarios").glob("*.yaml"))}
DEFAULT_CASES, SLOW_CASES = 120, 5180  # every seed below 5300 runs in one of the two suites
CASE_SECONDS = 10.0  # generous: the machine running the suite may be busy
SHORT_DURATION = 0.03  # s, before rounding to whole control periods: a run costs a few hundredths of a second


class CaseTimeout(BaseException):
    """Raised by the alarm inside a case that runs too long (a BaseException, so no handler swallows it)."""


# --- values a user might type ---------------------------------------------------
DEEP_EXPRESSIONS = ["-" * 995 + "x1", "1+" * 999 + "1", "(" * 500 + "1" + ")" * 500, "(" * 500,
                    "x1" + "**x1" * 600, "sin(" * 300 + "t" + ")" * 300, "1" * 400 + "*x1", "1" * 1999]
MALICIOUS = ["__import__('os').system('touch PWNED')", "open('PWNED', 'w').write('x')", "().__class__.__bases__",
             "x1.real", "t.__class__", "lambda: 1", "[i for i in (1, 2)]", "{i: i for i in (1,)}", "9**9**9",
             "10**10**10", "exec('1')", "sin(t)[0]", "sin(t, *x1)", "abs(x=1)", "'abc'", "b'x'", "f'{t}'",
             "x1 if t else 0", "(yield)", "1e999", "-1e999", "x1 = 1", "...", "None", "True + 1"]
UNICODE = ["θ", "名前", "\u202e", "x₁", "😀", "\u00a0", "e\u0301", "\t", "ﬁ", "\n", "\x00", "\r\n"]
LONG_STRINGS = ["x" * 300, "a/" * 200 + "b.xml", "../" * 120 + "x.yaml", "é" * 400, "m" * 5000 + ".xml"]
RETYPES = ["text", 7, -3, [1, 2], [], {"a": 1}, {}, True, False, None, 0.5, [[1, 2], [3]], "", " "]
EXTREMES = [1e308, -1e308, 1e-320, 0, 0.0, -1, -0.5, 10**400, -(10**400), 2**63, 2**64 + 1, 1e16]
NON_FINITE = [math.inf, -math.inf, math.nan, ".inf", "-.inf", ".nan", "inf", "nan", "1e999"]
SIZES = [1e12, 1e-12, 10**6, 10**9, 0, -5, 1e300, 10**20, 2**31, 3.5, 1e-300]

#: Places where a bad value is most interesting, tried more often than a uniform pick would.
HOT_PATHS = [("name",), ("seed",), ("plant", "model"), ("controller",), ("controller", "type"),
             ("controller", "sets"), ("controller", "network", "sets"), ("controller", "fuzzy", "sets"),
             ("controller", "Q"), ("controller", "R"), ("initial_state",), ("simulation", "duration"),
             ("simulation", "timestep"), ("simulation", "control_period"), ("disturbances",), ("limits",),
             ("outputs", "video", "fps"), ("metrics", "settling_band"), ("reference",), ("variations",),
             ("disturbances", 0, "torque", "j1", "rms_of", "scenario"), ("disturbances", 0, "torque", "j1", "sample_time"),
             ("disturbances", 0, "d", "d1")]

#: Edits of the file's text, for what a tree cannot hold (a cut file, nesting, bytes that are not UTF-8).
TEXT_EDITS = {
    "cut in half": lambda text: text[: len(text) // 2],
    "empty": lambda text: "",
    "deep flow list": lambda text: text + "\nextra: " + "[" * 5000 + "]" * 5000 + "\n",
    "5000-digit integer": lambda text: text + "\nseed: " + "7" * 5000 + "\n",
    "tab indentation": lambda text: text.replace("  ", "\t", 3),
    "python tag": lambda text: text + "\nseed: !!python/object/apply:os.system ['touch PWNED']\n",
    "not UTF-8": lambda text: text.replace("name:", "name: \udcff", 1),
    "duplicate anchors": lambda text: "a: &x [1]\nb: *x\n" + text,
    "recursive alias": lambda text: text + "\nextra: &loop [*loop]\n",
    "recursive controller": lambda text: text.replace("controller:", "controller: &loop\n  again: *loop", 1),
}


def _number(value) -> float:
    from fuzzy_sm.sim.expressions import evaluate_constant

    return evaluate_constant(value) if isinstance(value, str) else float(value)


def shortened(data: dict) -> dict:
    """The scenario cut to a whole number of control periods near ``SHORT_DURATION``, plots off."""
    data = copy.deepcopy(data)
    sim = data["simulation"]
    period = _number(sim.get("control_period") or sim.get("timestep", 0.001))
    sim["duration"] = round(max(1, round(SHORT_DURATION / period)) * period, 12)
    data.setdefault("outputs", {})["plot"] = False
    return data


def _paths(node, prefix=()):
    """Every path into the tree, (key or index, ...), containers included."""
    yield prefix
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield from _paths(value, prefix + (index,))


def _get(tree, path):
    for key in path:
        tree = tree[key]
    return tree


#: The kinds of mutation whose value is drawn from a pool as it stands.
_POOLS = {"retype": RETYPES, "extreme": EXTREMES, "non_finite": NON_FINITE, "size": SIZES,
          "long_string": LONG_STRINGS, "deep_expression": DEEP_EXPRESSIONS, "malicious": MALICIOUS}


def _value_for(rng: random.Random, old) -> tuple[str, object]:
    kind = rng.choice(["retype", "extreme", "non_finite", "size", "long_string", "deep_expression",
                       "malicious", "unicode", "grow_list", "empty", "nested"])
    if kind in _POOLS:
        return kind, copy.deepcopy(rng.choice(_POOLS[kind]))
    if kind == "unicode":
        return kind, rng.choice(UNICODE) + (old if isinstance(old, str) else "")
    if kind == "grow_list":
        item = old[0] if isinstance(old, list) and old else old
        # Thousands of copies of a mapping cost seconds in PyYAML alone: long lists are of plain values.
        lengths = [2, 7, 50] if isinstance(item, (dict, list)) else [2, 7, 50, 1000, 10_000]
        return kind, [copy.deepcopy(item) for _ in range(rng.choice(lengths))]
    if kind == "empty":
        return kind, type(old)() if isinstance(old, (list, dict, str)) else rng.choice([[], {}, ""])
    return kind, {"type": copy.deepcopy(old)} if rng.random() < 0.5 else [copy.deepcopy(old)]


def mutate(rng: random.Random, data: dict) -> str:
    """Apply one mutation in place; return what it did (for the failure message)."""
    paths = [p for p in _paths(data) if p]
    hot = [p for p in HOT_PATHS if p[:-1] in set(paths) | {()}]
    path = rng.choice(hot) if hot and rng.random() < 0.35 else rng.choice(paths)
    parent, key = _get(data, path[:-1]), path[-1]
    exists = (isinstance(parent, dict) and key in parent
              or isinstance(parent, list) and isinstance(key, int) and key < len(parent))
    if not isinstance(parent, (dict, list)):
        return f"{path}: unchanged (parent not a container)"
    action = rng.random()
    if exists and action < 0.12:
        del parent[key]
        return f"{path}: deleted"
    if isinstance(parent, dict) and action < 0.18:
        new_key = rng.choice(["unknown_key", "θ", "x" * 300, 7, "type", "", "名前", "a\nb", "\x00"])
        parent[new_key] = rng.choice(RETYPES + [1.0])
        return f"{path[:-1] + (new_key,)}: added key = {parent[new_key]!r}"[:400]
    kind, value = _value_for(rng, parent[key] if exists else None)
    if isinstance(parent, list) and not exists:
        parent.append(value)
    else:
        parent[key] = value
    return f"{path}: {kind} -> {value!r}"[:400]


def make_case(seed: int) -> tuple[str, dict, list[str]]:
    """Scenario name, mutated tree and the mutations' descriptions, all from ``seed``."""
    rng = random.Random(seed)
    name = rng.choice(sorted(BUNDLED))
    data = shortened(BUNDLED[name])
    if rng.random() < 0.05:
        data["outputs"]["plot"] = True  # a few cases write the plots too
    if rng.random() < 0.04:
        return name, data, [f"text: {rng.choice(sorted(TEXT_EDITS))}"]
    done = []
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        done.append(mutate(rng, data))
    return name, data, done


def _rms_files(data) -> set[str]:
    """The scenarios named by ``rms_of`` anywhere in the tree: the case folder needs them."""
    found = set()
    for path in _paths(data):
        node = _get(data, path)
        if isinstance(node, dict) and isinstance(node.get("rms_of"), dict):
            scenario = node["rms_of"].get("scenario")
            if isinstance(scenario, str) and scenario in BUNDLED:
                found.add(scenario)
    return found


def _listing(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


def _alarm(seconds: float):
    def ring(signum, frame):
        raise CaseTimeout(f"still running after {seconds} s")

    signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)


def run_case(seed: int, tmp_path: Path, monkeypatch) -> list[str]:
    """Run one case; return its problems (empty when it passes)."""
    name, data, mutations = make_case(seed)
    case_dir, cwd = tmp_path / "case", tmp_path / "cwd"
    case_dir.mkdir()
    cwd.mkdir()
    for referenced in _rms_files(data):
        (case_dir / referenced).write_text(yaml.safe_dump(shortened(BUNDLED[referenced]), sort_keys=False))
    file = case_dir / f"fuzz_{name}"
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=10**6)
    for mutation in mutations:
        if mutation.startswith("text: "):
            text = TEXT_EDITS[mutation.removeprefix("text: ")](text)
    file.write_bytes(text.encode("utf-8", errors="surrogateescape"))
    before = {d: _listing(d) for d in (ROOT, ROOT / "scenarios", ROOT / "models")}
    monkeypatch.chdir(cwd)
    err, out = io.StringIO(), io.StringIO()
    problems, code = [], None
    started = time.perf_counter()
    _alarm(CASE_SECONDS + 2)
    try:
        with warnings.catch_warnings(record=True) as caught, redirect_stderr(err), redirect_stdout(out):
            warnings.simplefilter("always")
            code = cli.main(["run", str(file), "--out", str(case_dir / "out"), "--no-video"])
    except (Exception, CaseTimeout, SystemExit) as escaped:  # noqa: BLE001 -- whatever escapes main is the finding
        problems.append(f"{type(escaped).__name__} escaped main from {_origin(escaped)}: {str(escaped)[:300]}")
        caught = []
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    elapsed = time.perf_counter() - started
    lines = [line for line in err.getvalue().splitlines() if line.strip()]
    if code in (0, 3):
        pass
    elif code == 2:
        if len(lines) != 1 or not lines[0].startswith(str(case_dir)):
            problems.append(f"exit 2 without exactly one line naming the file: {lines[:3]!r}"[:600])
    elif code is not None:
        problems.append(f"exit {code}: {lines[:3]!r}"[:600])
    if "Traceback" in err.getvalue():
        problems.append("a traceback on stderr")
    problems += [f"warning from {_project_path(w.filename)}:{w.lineno}: {w.category.__name__}: {str(w.message)[:200]}"
                 for w in caught]
    if elapsed > CASE_SECONDS:
        problems.append(f"took {elapsed:.1f} s")
    after = {d: _listing(d) for d in before}
    problems += [f"files appeared or vanished in {d}: {after[d] ^ before[d]}" for d in before if after[d] != before[d]]
    if _listing(cwd):
        problems.append(f"files appeared in the current directory: {_listing(cwd)}")
    if any(p.name == "PWNED" for p in tmp_path.rglob("*")):
        problems.append("a PWNED file was written")
    return [f"seed {seed}, {name}, mutations {mutations}: {p}" for p in problems]


def _project_path(filename: str) -> str:
    """``fuzzy_sm/sim/loop.py`` from a file's full name (the name itself outside the project)."""
    parts = Path(filename).parts
    return "/".join(parts[len(parts) - 1 - parts[::-1].index("fuzzy_sm"):]) if "fuzzy_sm" in parts else filename


def _origin(error: BaseException) -> str:
    """Where in the project an exception was raised: the innermost frame in ``fuzzy_sm``."""
    origin, frame = "outside fuzzy_sm", error.__traceback__
    while frame is not None:
        where = _project_path(frame.tb_frame.f_code.co_filename)
        if where.startswith("fuzzy_sm/"):
            origin = f"{where}:{frame.tb_lineno}"
        frame = frame.tb_next
    return origin


def check(seed: int, tmp_path: Path, monkeypatch) -> None:
    problems = run_case(seed, tmp_path, monkeypatch)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("seed", range(DEFAULT_CASES))
def test_fuzz(seed, tmp_path, monkeypatch):
    check(seed, tmp_path, monkeypatch)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(DEFAULT_CASES, DEFAULT_CASES + SLOW_CASES))
def test_fuzz_slow(seed, tmp_path, monkeypatch):
    check(seed, tmp_path, monkeypatch)


# --- oversized and many-node files (issue 28) -------------------------------------------------
SHAPE_CASES, SLOW_SHAPE_CASES = 6, 60


def shape_text(rng: random.Random) -> tuple[str, str]:
    """A YAML fragment of a random shape and size, and what it is."""
    kind = rng.choice(["wide flow", "wide block", "deep", "alias bomb", "long scalar", "many keys"])
    n = rng.choice([10, 1000, 60_000, 150_000, 1_000_000, 5_000_000])
    if kind == "wide flow":
        return kind + f" {n}", "[" + ",".join(["0"] * n) + "]"
    if kind == "wide block":
        n = min(n, 1_000_000)
        return kind + f" {n}", "\n" + "  - 1\n" * n
    if kind == "deep":
        depth = rng.choice([50, 101, 1000, 100_000])
        return kind + f" {depth}", "[" * depth + "]" * depth
    if kind == "alias bomb":
        levels, fan = rng.choice([3, 5, 9]), rng.choice([2, 10])
        lines = ["&l0 [1]"] + [f"&l{i} [{', '.join([f'*l{i - 1}'] * fan)}]" for i in range(1, levels)]
        return kind + f" {fan}^{levels}", "[" + ", ".join(lines) + "]"
    if kind == "long scalar":
        return kind + f" {n}", "'" + "x" * (n * 4) + "'"
    return kind + f" {min(n, 200_000)}", "{" + ", ".join(f"k{i}: {i}" for i in range(min(n, 200_000))) + "}"


def check_shape_case(seed: int, tmp_path: Path) -> None:
    from fuzzy_sm.scenario import ScenarioError, load_scenario

    rng = random.Random(seed)
    name = rng.choice(sorted(BUNDLED))
    what, fragment = shape_text(rng)
    text = yaml.safe_dump(shortened(BUNDLED[name]), sort_keys=False) + "extra: " + fragment + "\n"
    path = tmp_path / f"shape_{name}"
    path.write_text(text)
    started, refused = time.perf_counter(), False
    try:
        load_scenario(path)
    except ScenarioError as err:
        assert "\n" not in str(err) and str(err).startswith(str(path)), (seed, what, str(err)[:300])
        refused = err.field == "yaml" or err.field.startswith("line ")  # by a limit, or as YAML
    elapsed = time.perf_counter() - started
    # Refused in a second; a file within the limits (up to 100,000 nodes) is parsed and validated in a few.
    assert elapsed <= (1.0 if refused else 4.0), (seed, what, len(text), elapsed)


@pytest.mark.parametrize("seed", range(SHAPE_CASES))
def test_fuzz_shapes(seed, tmp_path):
    check_shape_case(seed, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(SHAPE_CASES, SHAPE_CASES + SLOW_SHAPE_CASES))
def test_fuzz_shapes_slow(seed, tmp_path):
    check_shape_case(seed, tmp_path)


# --- non-object JSON in every file read back ---------------------------------------------
JSON_CASES, SLOW_JSON_CASES = 4, 100
JSON_VALUES = ["[1]", "null", '"ok"', "3", "true", "{}", '{"status": [1]}', '{"fingerprint": {"a": 1}}',
               '{"systems": [1, 2]}', '{"systems": "x"}', "[" * 50_000 + "]" * 50_000, "1e400", "NaN", "",
               "\x00\xff", '{"scenario": 7}', '{"markdown": null, "fingerprint": "x"}', '[{"ladder": 1}]']


def check_json_case(seed: int, tmp_path: Path) -> None:
    from fuzzy_sm import runner
    from fuzzy_sm.ladder.report import bench_section
    from fuzzy_sm.provenance import read_stamp
    from fuzzy_sm.sweep import read_json
    from fuzzy_sm.tuned_sections import stored_section

    rng = random.Random(seed)
    value = rng.choice(JSON_VALUES)
    if rng.random() < 0.3:  # a file cut short
        value = value[: rng.randrange(len(value) + 1)]
    (tmp_path / "000").mkdir()
    for name in ("run.json", "sweep.json", "000/ladder.json", "000/tuned.json", "metrics.json"):
        (tmp_path / name).write_bytes(value.encode("utf-8", "surrogateescape"))
    stamp = read_stamp(tmp_path)
    assert stamp is None or isinstance(stamp, dict), (seed, value[:50])
    assert runner.folder_owner(tmp_path) in (None, *[v for v in [stamp and stamp.get("scenario")] if v])
    assert isinstance(read_json(tmp_path / "sweep.json"), dict)
    section = bench_section("000", tmp_path)
    assert section is None or "out of date" in section, (seed, value[:50])
    stored_section("000", "fingerprint", tmp_path)


@pytest.mark.parametrize("seed", range(JSON_CASES))
def test_fuzz_json(seed, tmp_path):
    check_json_case(seed, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(JSON_CASES, JSON_CASES + SLOW_JSON_CASES))
def test_fuzz_json_slow(seed, tmp_path):
    check_json_case(seed, tmp_path)


# --- concurrent writers and signals at random instants (slow: real processes) ------------------
def _cli_process(tmp_path: Path, *args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "fuzzy_sm", *map(str, args)], cwd=tmp_path, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)))


def _short_scenario(tmp_path: Path, duration: float) -> Path:
    data = shortened(BUNDLED["cartpole_lqr.yaml"])
    data["simulation"]["duration"] = duration
    path = tmp_path / "cartpole_lqr.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _folder_tells_the_truth(out: Path) -> dict | None:
    """The folder's run.json (``None`` if it has none), after checking it against metrics.json; nothing partial."""
    from fuzzy_sm.files import PARTIAL_PREFIX
    from fuzzy_sm.locks import LOCK_NAME

    if not out.exists():  # stopped before the folder was made
        return None
    left = [p.name for p in out.iterdir() if p.name.startswith(PARTIAL_PREFIX) or p.name == LOCK_NAME]
    assert not left, left
    if not (out / "run.json").exists():
        return None
    stamp = json.loads((out / "run.json").read_text())
    metrics = json.loads((out / "metrics.json").read_text())
    assert (stamp["seed"], stamp["status"]) == (metrics["seed"], metrics["status"]), (stamp, metrics)
    assert (out / "log.npz").is_file()
    return stamp


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
def test_fuzz_concurrent_writers(seed, tmp_path):
    rng = random.Random(seed)
    scenario = _short_scenario(tmp_path, rng.choice([1.0, 3.0]))
    processes = []
    for k in range(rng.choice([2, 3])):
        processes.append((k, _cli_process(tmp_path, "run", scenario, "--seed", k, "--no-video")))
        time.sleep(rng.uniform(0, 3))
    outcomes = [(k, p.wait(timeout=300), p.stderr.read()) for k, p in processes]
    for k, code, err in outcomes:
        assert code in (0, 2) and "Traceback" not in err, (seed, k, code, err)
        if code == 2:
            assert len(err.strip().splitlines()) == 1 and "in use by process" in err, (seed, k, err)
    stamp = _folder_tells_the_truth(tmp_path / "runs" / "cartpole_lqr")
    assert stamp is not None and stamp["seed"] in [k for k, code, _ in outcomes if code == 0], (seed, outcomes)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_fuzz_signals(seed, tmp_path):
    rng = random.Random(seed)
    number = rng.choice([signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
    out = tmp_path / "out"
    process = _cli_process(tmp_path, "run", _short_scenario(tmp_path, 5.0), "--out", out, "--no-video")
    # From the moment the command has started (its folder exists; Python's own imports before it are not
    # the command's), at a random instant of the run or of the writing of its outputs.
    deadline = time.monotonic() + 120
    while not out.exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(rng.uniform(0.0, 6.0))
    os.killpg(process.pid, number)
    code = process.wait(timeout=300)
    err = process.stderr.read()
    assert "Traceback" not in err, (seed, err)
    assert code in (0, 128 + number), (seed, number, code, err)
    stamp = _folder_tells_the_truth(out)
    if code == 128 + number:
        assert len(err.strip().splitlines()) == 1 and "interrupted" in err, (seed, err)
        assert stamp is None or stamp["status"] == "interrupted", (seed, stamp)
    else:
        assert stamp is not None and stamp["status"] == "ok", (seed, stamp)
