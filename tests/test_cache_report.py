"""A frame's memory traffic: every lookup's texel trace (textured, mirror, background, irradiance) cached."""

import numpy as np
import pytest

from sampling.cost import CacheModel, TexelTrace, simulate_cache
from sampling.environment.lighting import IRRADIANCE_SAMPLER
from sampling.report import cost as report_cost
from sampling.report.cost import TRAFFIC_FIELDS, frame_cost, frame_cost_parts, frame_trace, frame_traffic, merge_traces
from sampling.report.replay import record_lookups
from sampling.scene import render


@pytest.fixture(scope="module")
def batches():
    return record_lookups(render("plane", filter="bilinear", size=(24, 16)))


@pytest.mark.parametrize("overrides", [{"min_filter": "linear_mipmap_linear", "mag_filter": "linear"},
                                       {"min_filter": "linear_mipmap_linear", "max_anisotropy": 8.0}])
def test_frame_trace_covers_every_textured_lookup(batches, overrides):
    traced = [(b, frame_trace(b, overrides, 24 * 16)) for b in batches]
    traced = [(b, t) for b, t in traced if t is not None]
    assert traced, "the plane scene has textured materials"
    for batch, trace in traced:
        shown = batch.replay(overrides, True)
        assert trace.rows == int(np.sum(shown.texels))  # one row per texel the lookup counted
        assert set(np.unique(trace.sample)) <= set(batch.request.pixels.tolist())


def test_frame_cost_adds_the_textures(batches):
    overrides = {"min_filter": "linear_mipmap_linear", "mag_filter": "linear"}
    model = CacheModel(size_bytes=4096)
    parts = [simulate_cache(t, model, image_shape=(16, 24)) for t in
             (frame_trace(b, overrides, 24 * 16) for b in batches) if t is not None]  # fmt: skip
    total = frame_cost(batches, overrides, (16, 24), model)
    assert total.misses == sum(p.misses for p in parts) and total.accesses == sum(p.accesses for p in parts)
    assert total.bytes_per_pixel == pytest.approx(total.misses * 128 / (16 * 24))
    assert total.hit_rate == pytest.approx(total.hits / total.accesses)


def untraced(monkeypatch, name: str, only=lambda *args: True):
    """Make ``sampling.report.cost.<name>`` (a trace function) raise as a lookup without a trace would."""
    real = getattr(report_cost, name)

    def refuse(*args, **kwargs):
        if only(*args):
            raise NotImplementedError("sampler: this lookup has no texel trace (test double)")
        return real(*args, **kwargs)

    monkeypatch.setattr(report_cost, name, refuse)


def test_untraced_filters_raise(batches, monkeypatch):
    untraced(monkeypatch, "texel_rows")
    with pytest.raises(NotImplementedError):
        frame_cost(batches, {"min_filter": "linear_mipmap_linear"}, (16, 24))


def test_block_format_moves_fewer_bytes(batches):
    overrides = {"min_filter": "linear_mipmap_linear", "mag_filter": "linear"}
    rgba8 = frame_cost(batches, overrides, (16, 24), CacheModel())
    bc1 = frame_cost(batches, overrides, (16, 24), CacheModel(texel_format="bc1"))
    assert rgba8.accesses == bc1.accesses and 0 < bc1.bytes_per_pixel < rgba8.bytes_per_pixel
    assert bc1.unique_texels_per_pixel == rgba8.unique_texels_per_pixel  # texels, not blocks


TRILINEAR = {"min_filter": "linear_mipmap_linear", "mag_filter": "linear"}


@pytest.fixture(scope="module")
def mirror_batches():
    """The spheres scene: a textured floor, a mirror, a diffuse sphere and the sky behind them."""
    return record_lookups(render("spheres", filter="bilinear", size=(32, 24)))


@pytest.mark.parametrize("seamless", [True, False])
def test_mirror_trace_is_the_mirror_lookup(mirror_batches, seamless):
    """Σ weight · texel over a mirror pixel's rows, shaded as the mirror shades, is the replayed colour."""
    from sampling.scene.environment_shading import lighting_for
    from sampling.scene.materials import to_rgb

    batch = next(b for b in mirror_batches if b.request.material.kind == "mirror")
    scene = batch.request.scene
    cube = lighting_for(scene.environment).environment
    trace = frame_trace(batch, TRILINEAR, 32 * 24, seamless)
    assert set(np.unique(trace.sample)) == set(batch.request.pixels.tolist())
    looked_up = np.zeros((trace.num_samples, cube.channels))
    for k in np.unique(trace.level):
        rows = trace.level == k
        values = cube.level(int(k)).astype(np.float64)[trace.face[rows], trace.y[rows], trace.x[rows]]
        np.add.at(looked_up, trace.sample[rows], trace.weight[rows, None].astype(np.float64) * values)
    scale = np.asarray(batch.request.material.tint) * scene.environment.intensity
    shaded = to_rgb(looked_up[batch.request.pixels]) * scale
    np.testing.assert_allclose(shaded, batch.replay(TRILINEAR, seamless).color, rtol=2e-5, atol=1e-6)


def test_cube_lookups_add_to_the_frame(mirror_batches):
    model = CacheModel(size_bytes=4096)
    textured = [b for b in mirror_batches if b.request.material.kind == "textured"]
    cost = frame_cost_parts(mirror_batches, TRILINEAR, (24, 32), model)
    assert cost.untraced == () and set(cost.traced) == {b.name for b in mirror_batches}
    alone = frame_cost(textured, TRILINEAR, (24, 32), model)
    assert cost.stats.misses > alone.misses and cost.stats.bytes_per_pixel > alone.bytes_per_pixel
    # The mirror and the background read one cube map: one cache, their pixels merged in raster order.
    cube = [b for b in mirror_batches if b.name in ("chrome", "background")]
    traces = [frame_trace(b, TRILINEAR, 32 * 24) for b in cube]
    together = frame_cost(cube, TRILINEAR, (24, 32), model)
    merged = simulate_cache(merge_traces(traces), model, image_shape=(24, 32))
    assert together.misses == merged.misses and together.accesses == sum(t.rows for t in traces)
    fields = dict(zip(TRAFFIC_FIELDS, (cost.stats.bytes_per_pixel, cost.stats.hit_rate,
                                       cost.stats.unique_texels_per_pixel), strict=True))  # fmt: skip
    out = frame_traffic(mirror_batches, TRILINEAR, (24, 32), model)
    assert {k: v for k, v in out.items() if not k.startswith(("resident", "full_chain"))} == {
        **fields, "traffic_untraced": [], "traffic_partial": False}


def test_merged_trace_keeps_each_pixels_rows():
    a = TexelTrace(sample=[0, 0, 3], level=[0, 0, 0], x=[1, 2, 3], y=[0, 0, 0], face=[0, 0, 0], weight=[.5, .5, 1],
                   num_samples=4, level_sizes=((4, 4),))  # fmt: skip
    b = TexelTrace(sample=[1, 2, 2], level=[0, 0, 0], x=[0, 3, 2], y=[1, 1, 1], face=[0, 0, 0], weight=[1, .5, .5],
                   num_samples=4, level_sizes=((4, 4),))  # fmt: skip
    merged = merge_traces([a, b])
    np.testing.assert_array_equal(merged.sample, [0, 0, 1, 2, 2, 3])
    np.testing.assert_array_equal(merged.x, [1, 2, 0, 3, 2, 3])
    np.testing.assert_array_equal(merged.y, [0, 0, 1, 1, 1, 0])


def test_untraced_cube_lookups_make_the_traffic_partial(mirror_batches, monkeypatch):
    """Environment lookups without a trace make the figures null, never the rest's alone."""
    overrides = {"min_filter": "linear_mipmap_linear", "max_anisotropy": 8.0}
    untraced(monkeypatch, "texel_rows_cube", only=lambda cube, sampler, *rest: sampler is not IRRADIANCE_SAMPLER)
    model = CacheModel(size_bytes=4096)
    out = frame_traffic(mirror_batches, overrides, (24, 32), model)
    assert out["traffic_partial"] and sorted(out["traffic_untraced"]) == ["background", "chrome"]
    assert all(out[k] is None for k in TRAFFIC_FIELDS)
    rest = [b for b in mirror_batches if b.name in ("floor", "clay")]
    st = frame_cost(rest, overrides, (24, 32), model)
    traced = {k: v for k, v in out["traffic_traced"].items() if not k.startswith(("resident", "full_chain"))}
    assert traced == {"dram_bytes_per_pixel": st.bytes_per_pixel, "cache_hit_rate": st.hit_rate,
                      "unique_texels_per_pixel": st.unique_texels_per_pixel, "batches": ["floor", "clay"]}  # fmt: skip
    with pytest.raises(NotImplementedError, match="chrome"):
        frame_cost(mirror_batches, overrides, (24, 32), model)


def test_nothing_traced_is_null_not_partial(batches, monkeypatch):
    untraced(monkeypatch, "texel_rows")
    out = frame_traffic(batches, {"min_filter": "linear_mipmap_linear", "max_anisotropy": 16.0}, (16, 24))
    assert not out["traffic_partial"] and all(out[k] is None for k in TRAFFIC_FIELDS)
    assert out["traffic_untraced"]
