"""Blockwise sums, integrals, extremes and gradients give numpy's whole-array bits (fuzzy_sm.chunked).

The metrics of a long run and its phase plot are computed a block at a time so that memory stays flat
in the duration (docs/reliability.md, "Memory flat in the duration"); these tests hold them to the exact
results of the whole-array numpy expressions they replace, at lengths around the block boundaries and
numpy's pairwise split points, with values spread over many magnitudes (where a changed summation
order shows in the last bits).
"""

import numpy as np
import pytest

from fuzzy_sm import chunked, metrics
from fuzzy_sm.plots import envelope

RNG = np.random.default_rng(28)
#: Lengths around numpy's 8-way and 128-value blocks, and several leaves of the split tree.
LENGTHS = [0, 1, 2, 3, 7, 8, 9, 127, 128, 129, 130, 257, 1000, 1023, 1025, 4097, 70_001, 200_003]


def spread(n: int) -> np.ndarray:
    return RNG.standard_normal(n) * 10.0 ** RNG.integers(-6, 6, n)


def times(n: int, period: float = 1e-3) -> np.ndarray:
    return np.array([round(k * period, 12) for k in range(n)])  # the engine's times: steps not all equal


@pytest.mark.parametrize("n", LENGTHS)
def test_pairwise_sum_is_numpys_sum(n):
    a = spread(n)
    for leaf in (128, 136, 1000):
        assert chunked.pairwise_sum(n, lambda s, e: a[s:e], leaf) == np.add.reduce(a)


def test_pairwise_sum_visits_left_to_right_within_the_leaf():
    seen = []
    chunked.pairwise_sum(10_000, lambda s, e: seen.append((s, e)) or np.zeros(e - s), leaf=1000)
    assert [s for s, _ in seen] == sorted(s for s, _ in seen) and all(e - s <= 1000 for s, e in seen)
    assert seen[0][0] == 0 and seen[-1][1] == 10_000 and all(a[1] == b[0] for a, b in zip(seen, seen[1:]))
    with pytest.raises(ValueError):
        chunked.pairwise_sum(10, lambda s, e: np.zeros(e - s), leaf=100)


@pytest.mark.parametrize("n", [n for n in LENGTHS if n >= 2])
def test_metrics_equal_the_whole_array_expressions(n):
    t, e = times(n), spread(n)
    e[max(1, n // 3)] = 0.0
    whole = {
        "iae": float(np.trapezoid(np.abs(e), t)), "itae": float(np.trapezoid(t * np.abs(e), t)),
        "ise": float(np.trapezoid(np.square(e), t)), "isv": float(np.trapezoid(np.square(e), t)),
        "rmse": float(np.sqrt(np.mean(np.square(e)))), "max_abs": float(np.abs(e).max()),
        "chattering": float(np.abs(np.diff(e)).sum()) / float(t[-1] - t[0]),
        "overshoot": float(max(0.0, (-np.sign(e[0]) * e).max()) / abs(e[0]) * 100.0),
    }
    got = {"iae": metrics.iae(t, e), "itae": metrics.itae(t, e), "ise": metrics.ise(t, e),
           "isv": metrics.isv(t, e), "rmse": metrics.rmse(e), "max_abs": metrics.max_abs(e),
           "chattering": metrics.chattering(t, e), "overshoot": metrics.overshoot(e)}
    assert got == whole  # exact: the same bits
    band = float(np.median(np.abs(e)))
    outside = np.flatnonzero(np.abs(e) > band)
    expected = None if outside[-1] == n - 1 else float(t[outside[-1]])
    assert metrics.settling_time(t, e, band) == expected
    assert metrics.settling_time(t, e, np.inf) == 0.0


def test_metrics_of_a_long_signal_with_non_finite_values():
    n = 150_001
    t, e = times(n), spread(n)
    e[77_777] = np.nan
    assert np.isnan(metrics.max_abs(e)) and np.isnan(float(np.abs(e).max()))
    assert np.isnan(metrics.iae(t, e)) and np.isnan(metrics.rmse(e))
    e[77_777] = np.inf
    assert metrics.iae(t, e) == float(np.trapezoid(np.abs(e), t)) == np.inf


@pytest.mark.parametrize("n", [2, 3, 4, 130, 70_001, 140_000])
@pytest.mark.parametrize("uniform", [True, False])
def test_gradient_is_numpys(n, uniform):
    t = np.arange(n) * 0.5 if uniform else times(n)
    f = np.cumsum(spread(n))
    for rows in (1, 7, chunked.LEAF) if n < 1000 else (1000, chunked.LEAF):
        got = chunked.gradient(f, t, rows)
        assert np.array_equal(got.view(np.int64), np.gradient(f, t).view(np.int64))
    with pytest.raises(ValueError):
        chunked.gradient(f[:1], t[:1])


def test_envelope_keeps_its_indices_with_non_finite_values():
    n = 120_000
    a, b = spread(n), spread(n)
    a[5000:5003] = [np.nan, np.inf, -np.inf]
    keep = envelope(a, b)
    # The previous form: each series made finite whole, then argmin/argmax per bucket.
    buckets = 40_000 // 5
    edges = np.linspace(0, n, buckets + 1).astype(int)
    expected = [edges[:-1], [n - 1]]
    for values in (a, b):
        values = np.where(np.isfinite(values), values, 0.0)
        expected += [edges[:-1] + np.array([values[x:y].argmin() for x, y in zip(edges[:-1], edges[1:])]),
                     edges[:-1] + np.array([values[x:y].argmax() for x, y in zip(edges[:-1], edges[1:])])]
    assert np.array_equal(keep, np.unique(np.concatenate(expected)))


def test_the_metrics_of_a_long_error_hold_no_copy_of_it():
    """Each blockwise metric holds its inputs and a block: well under one more column (8 MB at 1M samples),
    where the whole-array forms held three or four (and a recursive closure once kept them until the GC ran)."""
    import tracemalloc

    n = 1_000_000
    t, e = np.arange(n) * 1e-3, spread(n)
    tracemalloc.start()
    try:
        for name, metric in metrics.metrics_of("output"):
            tracemalloc.reset_peak()
            before = tracemalloc.get_traced_memory()[0]
            metric.function(t, e, metrics.MetricContext())
            current, peak = tracemalloc.get_traced_memory()
            assert peak - before < 2e6 and current - before < 1e5, (name, peak - before, current - before)
    finally:
        tracemalloc.stop()


def test_a_metric_keeps_no_reference_to_its_signal():
    """A signal is freed when its metric returns, not when the garbage collector next runs: the error of
    each tracked output (a fresh column) is gone before the next is read (no reference cycle holds it)."""
    import gc
    import weakref

    t = times(300_000)
    gc.disable()
    try:
        for kind, function in (("output", lambda t, e: metrics.output_metrics(t, e, 0.01)),
                               ("control", metrics.control_metrics)):
            signal = spread(len(t))
            alive = weakref.ref(signal)
            function(t, signal)
            del signal
            assert alive() is None, kind
    finally:
        gc.enable()


def test_a_streamed_difference_is_the_difference_of_the_columns(tmp_path):
    """``LogFile.difference`` subtracts block by block as it reads (one column held): the bits of ``a - b``."""
    from fuzzy_sm.log import BLOCK_ROWS, Log, LogFile

    n = 2 * BLOCK_ROWS + 123
    names = dict(state_names=("x1", "x2"), reference_names=("r1",), input_names=("u",), disturbance_names=(),
                 signal_names=("S",))
    log = Log(t=times(n), x=spread(2 * n).reshape(n, 2), reference=spread(n)[:, None], u=spread(n)[:, None],
              disturbance=np.zeros((n, 0)), signals=spread(n)[:, None], qpos=np.zeros((n, 1)), **names)
    log.save(tmp_path / "log.npz")
    streamed = LogFile.open(tmp_path / "log.npz")
    for a, b in (("x1", "r1"), ("x1", "x2"), ("u", "S"), ("x2", "t"), ("t", "x1")):
        for source in (log, streamed):
            assert np.array_equal(source.difference(a, b), log[a] - log[b], equal_nan=True), (a, b)
        rate = spread(n)
        expected = log[a] - rate
        assert np.array_equal(streamed.difference(a, rate.copy()), expected)
        assert np.array_equal(log.difference(a, rate.copy()), expected)
