"""The report's traffic stage's shortcuts against their plain definitions: the same figures, bit for bit.

frame_traffic reads each pixel's rows where the trace kernels wrote them (no merged trace), takes
the counts and λ from the render's own replay instead of running each lookup again, prices a
texture a report already priced once (the memo), and finds the resident tiles from the address
pass's flags instead of a marking pass over the rows.
"""

import numpy as np
import pytest

from sampling.cost import CacheModel, TexelTrace
from sampling.cost.cache import simulate_rows
from sampling.cost.model import address_tables
from sampling.cost.texel_trace import texel_rows
from sampling.cost.trace import IndexedRows
from sampling.report import select_configs
from sampling.report.configs import DEFAULT_FILTERS
from sampling.report.cost import DEFAULT_MODEL, TrafficJob, frame_trace, frame_traces, frame_traffic, frames_traffic
from sampling.report.replay import record_lookups, replay_frame
from sampling.report.residency import flagged_tile_keys, frame_residency
from sampling.residency.layout import ChainLayout
from sampling.residency.tiles import touched_tile_keys
from sampling.scene import render
from sampling.texture import Texture


@pytest.fixture(scope="module")
def batches():
    return record_lookups(render("default", filter="bilinear", size=(40, 24)))


def _plain_figures(batches, config, shape, model):
    """The figures from merged traces, each texture simulated whole and its tiles marked row by row."""
    traces = frame_traces(batches, config.sampler, shape[0] * shape[1], config.seamless)
    st = traces.cost(model, shape).stats
    return {"dram_bytes_per_pixel": st.bytes_per_pixel, "cache_hit_rate": st.hit_rate,
            "unique_texels_per_pixel": st.unique_texels_per_pixel,
            **frame_residency(traces, model.texel_format)}  # fmt: skip


@pytest.mark.parametrize("model", [DEFAULT_MODEL, CacheModel(size_bytes=4096, ways=4, layout="morton")])
def test_replay_stats_memo_and_threads_give_the_plain_figures(batches, model):
    memo: dict = {}
    shape = (24, 40)
    configs = select_configs(",".join(DEFAULT_FILTERS))
    frames = [replay_frame(batches, c.sampler, c.seamless) for c in configs]
    done = []
    together = frames_traffic([TrafficJob(batches, c.sampler, c.seamless, (f.lod, f.texels))
                               for c, f in zip(configs, frames, strict=True)], shape, model, progress=done.append)
    for config, frame, threaded in zip(configs, frames, together, strict=True):
        fast = frame_traffic(batches, config.sampler, shape, model, seamless=config.seamless,
                             lookup_stats=(frame.lod, frame.texels), memo=memo)  # fmt: skip
        alone = frame_traffic(batches, config.sampler, shape, model, seamless=config.seamless)
        plain = _plain_figures(batches, config, shape, model)
        for key, value in plain.items():
            assert threaded[key] == fast[key] == alone[key] == value, (config.name, key)
        assert threaded == alone
    # The irradiance lookups are the same for every filter: priced once, as the cube lookups SAT
    # falls back to trilinear for.
    assert len(memo) < 4 * len(configs) and len(done) == len(memo) and done[-1] == 1.0


def test_stochastic_traffic_traces_the_renders_draws(batches):
    """A stochastic lookup's trace draws what the render drew: each pixel's random numbers keyed by its pixel."""
    import dataclasses

    from sampling.cost import texel_trace

    overrides = {"min_filter": "linear_mipmap_linear", "stochastic": "bilinear"}
    batch = next(b for b in batches if getattr(b.request.material, "kind", None) == "textured")
    request = batch.request
    sampler = dataclasses.replace(request.material.sampler, **overrides)
    args = (request.material.texture, sampler, request.buffer("uv"), request.buffer("duv_dx"), request.buffer("duv_dy"))
    drawn = texel_trace(*args, **request.stochastic_args(sampler))  # the shader's own keywords (shade_textured)
    trace = frame_trace(batch, overrides, 40 * 24)
    for name in ("level", "x", "y", "weight"):
        np.testing.assert_array_equal(getattr(trace, name), getattr(drawn, name))
    default = texel_trace(*args)  # keyed by the sample's place in the batch: other draws, which this tells apart
    assert not all(np.array_equal(getattr(default, n), getattr(drawn, n)) for n in ("level", "x", "y"))


def test_lookup_stats_of_another_size_are_refused():
    tex = Texture(np.random.default_rng(1).random((16, 16, 1)).astype(np.float32))
    from sampling.sampler import Sampler

    uv = np.random.default_rng(2).random((10, 2)).astype(np.float32)
    with pytest.raises(ValueError, match="^lookup_stats: "):
        texel_rows(tex, Sampler(), uv, lookup_stats=(np.zeros(9, np.float32), np.ones(9, np.int32)))


def test_indexed_rows_keep_each_units_counted_rows():
    rng = np.random.default_rng(5)
    capacity = rng.integers(0, 6, 40)
    count = np.minimum(capacity, rng.integers(0, 6, 40))
    start = np.concatenate([[0], np.cumsum(capacity)[:-1]])
    total = int(capacity.sum())
    sizes = ((8, 8), (4, 4), (2, 2), (1, 1))
    fields = {"level": rng.integers(0, 4, total), "x": rng.integers(0, 2, total), "y": rng.integers(0, 2, total),
              "face": np.zeros(total, np.int64), "weight": rng.random(total)}  # fmt: skip
    fields = {k: v.astype(np.float32 if k == "weight" else np.int32) for k, v in fields.items()}
    rows = IndexedRows(**fields, start=start.astype(np.int32), count=count.astype(np.int32), level_sizes=sizes)
    trace = rows.trace()
    kept = np.concatenate([np.arange(s, s + c) for s, c in zip(start, count, strict=True)]).astype(np.int64)
    np.testing.assert_array_equal(trace.sample, np.repeat(np.arange(40), count))
    for name in fields:
        np.testing.assert_array_equal(getattr(trace, name), fields[name][kept])
    assert trace.rows == rows.rows == count.sum()


@pytest.mark.parametrize("faces, fmt", [(1, "rgba8"), (1, "bc1"), (6, "rgba32f"), (1, "sat")])
def test_flagged_tiles_are_the_marked_rows_tiles(faces, fmt):
    rng = np.random.default_rng(11)
    sizes = ((600, 300), (300, 150), (150, 75), (75, 37), (37, 18), (18, 9), (9, 4), (4, 2), (2, 1), (1, 1))
    if faces == 6:
        sizes = tuple((s, s) for s in (256, 128, 64, 32, 16, 8, 4, 2, 1))
    n = 3000  # sparse: most tiles untouched
    level = rng.integers(0, len(sizes), n)
    wh = np.asarray(sizes)[level]
    x, y = rng.integers(-1, wh[:, 0] + 1), rng.integers(-1, wh[:, 1] + 1)  # border reads mark nothing
    weight = np.where(rng.random(n) < 0.3, 0.0, rng.random(n)).astype(np.float32)  # nor do zero weights
    face = rng.integers(0, faces, n)
    trace = TexelTrace(sample=np.arange(n), level=level, x=x, y=y, face=face, weight=weight, num_samples=n,
                       level_sizes=sizes, faces=faces)  # fmt: skip
    layout = ChainLayout.of(sizes, faces, fmt)
    # The address pass's flags of the same rows, one pixel per sample.
    sim = simulate_rows(IndexedRows.of_trace(trace), CacheModel(), image_shape=(1, n))
    tables = address_tables(CacheModel(), sizes, faces)
    inside = (x >= 0) & (y >= 0) & (x < wh[:, 0]) & (y < wh[:, 1]) & (weight != 0)
    expect = np.zeros(tables.total_texels, np.uint8)
    expect[(tables.texel_base[face * len(sizes) + level] + y * wh[:, 0] + x)[inside]] = 1
    np.testing.assert_array_equal(sim.weighted, expect)
    np.testing.assert_array_equal(flagged_tile_keys(layout, sim.weighted), touched_tile_keys(trace, layout))
