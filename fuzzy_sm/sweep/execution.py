"""Running a sweep: its chunks, one by one here, in a pool of processes, or on Ray across machines.

Runs are grouped into chunks of one scenario each (:func:`_chunk_size` says how many),
and each chunk runs as one batch (:func:`~fuzzy_sm.engine.batch.run_batch`), or one by one where
batching is not possible (:func:`execute_chunk`: plain data in, plain data out, so that
a chunk travels to a process or a Ray worker as the scenario's text and seeds, never
MuJoCo objects). :func:`run_sweep` saves every chunk that finishes in the folder's
:class:`~fuzzy_sm.sweep.store.ResultStore`; Ctrl-C discards only the chunks in progress.
Pool workers leave Ctrl-C to the parent, which ends them (:func:`worker_pool`).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path

import yaml
from pydantic import ValidationError

from .. import stops
from ..errors import Interrupted, MachineError
from ..locks import folder_lock
from .definition import Plan, SweepError, fingerprint, variant
from .store import ResultStore, _flatten, _read_json, ensure_writable_folder


def execute_chunk(scenario_text: str, scenario_path: str, rows: list[tuple[int, int, dict]], nthread: int = 0) -> list[dict]:
    """Run one chunk: ``rows`` of ``(run, seed, overrides)`` of one scenario. Plain data in, plain data out.

    This is what a Ray worker executes: it receives the scenario's text (never MuJoCo
    objects), builds every run, and steps them together where it can.
    """
    from .. import runner
    from ..engine.batch import NotBatchable, run_batch, run_one_by_one
    from ..scenario import LoadedScenario, ScenarioError, build, validate_scenario

    base = yaml.safe_load(scenario_text)
    path = Path(scenario_path)
    setups, built, out = [], [], []
    for run, seed, overrides in rows:
        data = variant(base, overrides, seed)
        try:  # validated when planned; building checks what validation cannot (a positive mass, ...)
            setups.append(build(LoadedScenario(validate_scenario(data), path,
                                               yaml.safe_dump(data, sort_keys=False))))
            built.append((run, seed, overrides))
        except (ScenarioError, ValidationError) as err:
            out.append({"run": run, "scenario": base.get("name"), "seed": seed, **overrides, "engine": "",
                        "status": "invalid", "message": str(err)})
    if not setups:
        return out
    try:
        results = run_batch([setup.loop for setup in setups], nthread=nthread)
        engine = "batch"
    except NotBatchable:
        results = run_one_by_one([setup.loop for setup in setups])
        engine = "one by one"
    for (run, seed, overrides), setup, result in zip(built, setups, results, strict=True):
        document = runner.metrics_document(setup, result)
        document.pop("settling_band", None)
        path = result.engine or {}  # the form of the loop that ran it (docs/engine.md, "Which path a run took")
        out.append({"run": run, "scenario": setup.scenario.name, "seed": seed, **overrides, "engine": engine,
                    "engine_path": path.get("path") or "", "engine_reason": path.get("reason") or "",
                    **_flatten(document)})
    return out

def _chunk_size(loaded, requested: int | None, pending: int, workers: int) -> int:
    """Runs per batch: what was asked, or at most 64, at least four chunks per worker, logs of at most 256 MB.

    Measured (benchmarks/sweep_throughput.py): the closed loop's throughput per
    process grows up to 64 simulations and is flat beyond; smaller chunks balance
    the processes, show progress and save results more often, so a sweep too
    small to give every worker four chunks of 64 gets smaller ones. The runs are
    spread evenly over a whole number of chunks per worker (1000 runs on two
    workers: 16 chunks of 63 runs, the last 55, rather than 15 of 64 and one of 40),
    so that the workers finish together.
    """
    if requested:
        return requested
    from ..scenario import build

    setup = build(loaded)
    columns = setup.plant.n_states + setup.plant.n_inputs + len(setup.controller.metric_signals)
    per_run = setup.loop.n_control * columns * 8
    workers = max(1, workers)
    chunks = workers * max(4, math.ceil(pending / (64 * workers)))
    return int(max(1, min(math.ceil(pending / chunks), (256 * 2**20) // per_run)))


def run_sweep(p: Plan, folder: Path, *, backend: str = "local", jobs: int = 1, nthread: int = 0,
              address: str | None = None, fresh: bool = False,
              on_chunk: Callable[[int, int, float], None] | None = None) -> ResultStore:
    """Run every pending run of the plan; ``on_chunk(done, total, elapsed)`` after each chunk.

    Ctrl-C keeps the finished chunks, discards the chunks in progress and raises
    :class:`~fuzzy_sm.errors.Interrupted`; a fault of the disk raises :class:`~fuzzy_sm.errors.MachineError`,
    checked before the first run too.
    """
    folder = ensure_writable_folder(folder)
    with folder_lock(folder, "fuzzy-sm sweep " + p.name):  # one writer per folder (fuzzy_sm.locks)
        return _run_sweep(p, folder, backend, jobs, nthread, address, fresh, on_chunk)


def _in_run_order(store: ResultStore, failing: bool) -> None:
    """``results.csv`` in run order at the end of a sweep; after a failure, without hiding it."""
    if not failing:
        store.put_in_run_order()
        return
    with contextlib.suppress(Exception, KeyboardInterrupt):
        store.put_in_run_order()


def _run_sweep(p: Plan, folder: Path, backend: str, jobs: int, nthread: int, address: str | None, fresh: bool,
               on_chunk) -> ResultStore:
    """:func:`run_sweep` once its folder is checked and locked."""
    stamp = {"name": p.name, "fingerprint": fingerprint(p), "runs": len(p.rows),
             "scenarios": [_relative(s.path) for s in p.scenarios], "sweep": json.loads(p.config.model_dump_json())}
    meta = folder / "sweep.json"
    try:
        if fresh:
            for stale in (folder / "results.csv", meta):
                stale.unlink(missing_ok=True)
        elif meta.exists() and _read_json(meta).get("fingerprint") != stamp["fingerprint"]:
            raise SweepError(f"{folder} holds another sweep (different scenarios or definition); "
                             "use --fresh or another --out")
        meta.write_text(json.dumps(stamp, indent=2) + "\n")
    except OSError as err:
        raise MachineError.from_os_error(err) from None
    store = ResultStore(folder)
    pending = [r for r in p.rows if r[0] not in store.done]
    chunks, workers = [], jobs if backend == "local" else _ray_workers(address)
    for index, loaded in enumerate(p.scenarios):
        mine = [r for r in pending if r[1] == index]
        size = _chunk_size(loaded, p.config.chunk, len(mine), workers)
        chunks += [(loaded, mine[i : i + size]) for i in range(0, len(mine), size)]
    total, done, started = len(p.rows), len(store.done), time.perf_counter()

    def finished(rows):
        nonlocal done
        store.append(rows)
        done += len(rows)
        if on_chunk:
            on_chunk(done, total, time.perf_counter() - started)

    payloads = [(loaded.text, str(loaded.path), [(run, seed, overrides) for run, _, seed, overrides in rows])
                for loaded, rows in chunks]
    try:
        _execute(payloads, backend, jobs, nthread, address, finished)
    except KeyboardInterrupt:
        _in_run_order(store, failing=True)
        raise Interrupted(f"{store.path}: interrupted{stops.described()}; {len(store.done)} of {total} runs are kept "
                          "there (the chunks in progress were discarded); the same command runs the rest") from None
    except BaseException:
        _in_run_order(store, failing=True)
        raise
    _in_run_order(store, failing=False)
    return store


def _execute(payloads, backend: str, jobs: int, nthread: int, address: str | None, finished) -> None:
    """Run every chunk on the backend, ``finished(rows)`` as each one ends (in any order)."""
    if backend == "ray":
        _run_on_ray(payloads, address, finished)
    elif jobs > 1:
        from concurrent.futures import as_completed

        with worker_pool(jobs, _single_threaded) as pool:
            futures = [pool.submit(execute_chunk, *payload, 1) for payload in payloads]
            _save_as_they_finish((f.result for f in as_completed(futures)), finished,
                                 stop=lambda: [f.cancel() for f in futures])
    else:
        for payload in payloads:
            finished(execute_chunk(*payload, nthread))


@contextlib.contextmanager
def worker_pool(jobs: int, initializer: Callable[[], None] | None = None):
    """A process pool whose workers leave Ctrl-C to this process, and end with the block.

    A terminal sends Ctrl-C to every process of its group; the workers ignore it, so
    that this process alone decides (no traceback from a worker). Leaving the block
    early (Ctrl-C, a failure) ends the workers at once, discarding what they were running.
    """
    from concurrent.futures import ProcessPoolExecutor

    from ..plugins import loaded

    # The workers load this process's plugins too: a forked worker inherits its registries,
    # a spawned one (another start method, another OS) would not.
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_start_worker, initargs=(initializer, loaded()))
    try:
        yield pool
    except BaseException:
        _end_workers(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _start_worker(initializer: Callable[[], None] | None, plugin_specs: tuple[str, ...] = ()) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from ..plugins import load_all
    from ..stops import default_in_worker

    default_in_worker()  # the parent ends its workers with SIGTERM: it must not become a KeyboardInterrupt here

    load_all(plugin_specs)
    if initializer is not None:
        initializer()


def _execute_with_plugins(plugin_specs: tuple[str, ...], *payload) -> list[dict]:
    """:func:`execute_chunk` in a Ray worker, after loading the plugins the sweep was started with."""
    from ..plugins import load_all

    load_all(plugin_specs)
    return execute_chunk(*payload)


def _end_workers(pool) -> None:
    """Terminate a pool's worker processes (Python 3.14's ``terminate_workers``; before it, its process table)."""
    if hasattr(pool, "terminate_workers"):
        pool.terminate_workers()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(OSError, ValueError):
            process.terminate()


def _save_as_they_finish(outcomes, finished, stop=lambda: None) -> None:
    """Save every chunk that finishes (``outcomes`` yields a getter per finished chunk); after a
    failure, ``stop`` what has not started, keep saving what the other workers finish, then raise it."""
    failure = None
    for get in outcomes:
        try:
            rows = get()
        except Exception as err:
            if failure is None:
                failure = err
                stop()
            continue
        finished(rows)
    if failure is not None:
        raise failure


def _relative(path: Path) -> str:
    try:
        return os.path.relpath(Path(path).resolve())
    except ValueError:  # another drive
        return str(path)


def _single_threaded() -> None:
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = "1"


def _ray(address: str | None):
    """Ray, connected to the cluster at ``address`` (or a local one started here)."""
    try:
        import ray
    except ImportError:
        raise SweepError("--backend ray needs Ray: pip install -e \".[ray]\"") from None
    if not ray.is_initialized():
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False,
                 runtime_env={"env_vars": {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}})
    return ray


def _ray_workers(address: str | None) -> int:
    return int(_ray(address).cluster_resources().get("CPU", 1))


def _run_on_ray(payloads, address: str | None, finished) -> None:
    ray = _ray(address)
    from ..plugins import loaded

    remote = ray.remote(num_cpus=1)(_execute_with_plugins)
    pending = [remote.remote(loaded(), *payload, 1) for payload in payloads]

    def outcomes():
        nonlocal pending
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            yield lambda ref=ready[0]: ray.get(ref)

    try:
        _save_as_they_finish(outcomes(), finished)
    except BaseException:  # Ctrl-C, or saving failed: the chunks still out are discarded, as by the local pool
        for ref in pending:
            with contextlib.suppress(Exception):
                ray.cancel(ref, force=True)
        raise
