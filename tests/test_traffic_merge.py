"""merge_traces and TexelTrace.rebuilt: the fast paths of the report's traffic stage against their plain definitions."""

from __future__ import annotations

import numpy as np
import pytest

from sampling.cost import TexelTrace
from sampling.cost.cache import pixel_order
from sampling.report.cost import merge_traces

FIELDS = ("sample", "level", "x", "y", "face", "weight")


def _trace(rng: np.random.Generator, samples: np.ndarray, num_samples: int) -> TexelTrace:
    counts = rng.integers(0, 5, samples.size)
    rows = int(counts.sum())
    return TexelTrace(sample=np.repeat(samples, counts).astype(np.int64),
                      level=rng.integers(0, 3, rows).astype(np.int32),
                      x=rng.integers(-1, 4, rows).astype(np.int32), y=rng.integers(-1, 4, rows).astype(np.int32),
                      face=np.zeros(rows, np.int32), weight=rng.random(rows).astype(np.float32),
                      num_samples=num_samples, level_sizes=((4, 4), (4, 4), (4, 4)))  # fmt: skip


@pytest.mark.parametrize("overlap", [False, True])
def test_merge_traces_is_the_stable_sort_by_sample(overlap: bool) -> None:
    rng = np.random.default_rng(23)
    n = 997
    owner = rng.integers(0, 3, n)  # disjoint pixel sets, as a frame's batches are
    parts = [np.flatnonzero(owner == k) for k in range(3)]
    if overlap:  # pixels read by several traces: each trace's rows follow the earlier traces' rows
        parts = [np.sort(rng.choice(n, 400, replace=False)) for _ in range(3)]
    traces = [_trace(rng, p, n) for p in parts]
    merged = merge_traces(traces)
    cat = {name: np.concatenate([getattr(t, name) for t in traces]) for name in FIELDS}
    order = np.argsort(cat["sample"], kind="stable")
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(merged, name), cat[name][order], err_msg=name)
        assert getattr(merged, name).dtype == getattr(traces[0], name).dtype
    checked = TexelTrace(**{name: getattr(merged, name) for name in FIELDS}, num_samples=n,
                         level_sizes=merged.level_sizes)  # fmt: skip
    assert checked.rows == sum(t.rows for t in traces)


def test_rebuilt_keeps_fields_and_drops_the_grid() -> None:
    rng = np.random.default_rng(5)
    t = _trace(rng, np.arange(12), 12)
    t = TexelTrace(**{name: getattr(t, name) for name in FIELDS}, num_samples=12, level_sizes=t.level_sizes,
                   grid_shape=(3, 4))  # fmt: skip
    r = t.rebuilt(sample=t.sample * 2, num_samples=24)
    assert r.grid_shape is None and r.num_samples == 24 and r.level_sizes == t.level_sizes
    np.testing.assert_array_equal(r.sample, t.sample * 2)
    np.testing.assert_array_equal(r.weight, t.weight)


def test_pixel_order_is_shared_and_read_only() -> None:
    pixels, starts = pixel_order((16, 24), "tiles", 2)
    again, _ = pixel_order((16, 24), "tiles", 2)
    assert again is pixels and not pixels.flags.writeable and not starts.flags.writeable
    assert np.array_equal(np.sort(pixels), np.arange(16 * 24))
