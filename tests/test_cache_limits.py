"""The cache model at any size and associativity: unbounded caches, LRU inclusion up to 1 GiB, the
oracle's own checks, and arguments whose cost or meaning once depended on the model, not the trace."""

import dataclasses
import tracemalloc

import cache_ref
import numpy as np
import pytest
from test_cache import random_trace

import sampling
from sampling.cost import CacheModel, TexelTrace, simulate_cache
from sampling.cost.cache import pixel_order


def line_sequence(texels, size=(8, 1)):
    """One sample per pixel of a 1 x n image, each reading one rgba32f texel of a single level (one line each)."""
    n = len(texels)
    zeros = np.zeros(n, np.int32)
    return TexelTrace(sample=np.arange(n), level=zeros, x=np.asarray(texels, np.int32), y=zeros, face=zeros,
                      weight=np.ones(n, np.float32), num_samples=n, level_sizes=(size,))  # fmt: skip


def counts(st):
    return st.accesses, st.hits, st.misses, st.cold_misses


def oracle_counts(ref):
    return ref["accesses"], ref["hits"], ref["misses"], ref["cold_misses"]


def test_the_oracle_by_hand_and_lru_against_fifo(device):
    """A B A C B in one 2-way set: LRU evicts B for C and misses B again (4 misses); FIFO evicts A (3)."""
    trace = line_sequence([0, 1, 0, 2, 1])
    args = (trace, 32, 16, 2, "linear", "rgba32f", (1, 5), "scanline", 1)
    assert oracle_counts(cache_ref.simulate(*args)) == (5, 1, 4, 3)
    assert oracle_counts(cache_ref.simulate(*args, policy="fifo")) == (5, 2, 3, 3)
    model = CacheModel(size_bytes=32, line_bytes=16, ways=2, layout="linear", texel_format="rgba32f")
    assert counts(simulate_cache(trace, model, image_shape=(1, 5), order="scanline", device=device)) == (5, 1, 4, 3)
    unbounded = cache_ref.simulate(trace, None, 16, None, "linear", "rgba32f", (1, 5), "scanline", 1)
    assert oracle_counts(unbounded) == (5, 2, 3, 3)


def test_the_random_traces_tell_lru_from_fifo(device):
    """The traces the oracle checks the simulator on are ones where a wrong replacement policy shows."""
    rng = np.random.default_rng(300)
    differ = 0
    for _ in range(8):
        trace, img = random_trace(rng, max_rows=12)
        args = (trace, 4 * 2 * 16, 16, 2, "tiled", "rgba8", img, "tiles", 1)
        lru, fifo = cache_ref.simulate(*args), cache_ref.simulate(*args, policy="fifo")
        differ += lru["misses"] != fifo["misses"]
        model = CacheModel(size_bytes=128, line_bytes=16, ways=2, layout="tiled")
        assert counts(simulate_cache(trace, model, image_shape=img, device=device)) == oracle_counts(lru)
    assert differ >= 4


@pytest.mark.parametrize("seed", range(3))
def test_unbounded_misses_are_the_distinct_lines(device, seed):
    rng = np.random.default_rng(310 + seed)
    trace, img = random_trace(rng, faces=int(rng.choice([1, 6])), max_rows=10)
    layout, order = str(rng.choice(["linear", "tiled", "morton"])), str(rng.choice(["tiles", "scanline", "morton"]))
    caches = seed + 1
    model = CacheModel(size_bytes=None, line_bytes=32, layout=layout)
    assert model.ways is None and model.sets is None
    st = simulate_cache(trace, model, image_shape=img, order=order, caches=caches, device=device, partitions=2)
    ref = cache_ref.simulate(trace, None, 32, None, layout, "rgba8", img, order, caches)
    assert counts(st) == oracle_counts(ref)
    assert st.misses == st.cold_misses
    if caches == 1:
        assert st.misses == round(st.lines_per_pixel * img[0] * img[1]) == ref["lines"]


def scattered_trace(rng, texture=128, pixels=(32, 32), reads=6):
    """Each pixel reads a few texels near a random walk over a texture x texture level: reuse at every distance."""
    n = pixels[0] * pixels[1]
    walk = np.cumsum(rng.integers(-3, 4, (n, 2)), axis=0) + texture // 2
    spot = np.repeat(walk, reads, axis=0) + rng.integers(-2, 3, (n * reads, 2))
    far = rng.random(n * reads) < 0.1  # some reads anywhere: lines whose reuse distance is large
    spot[far] = rng.integers(0, texture, (int(far.sum()), 2))
    x, y = (np.mod(spot[:, k], texture).astype(np.int32) for k in (0, 1))
    zeros = np.zeros(n * reads, np.int32)
    return TexelTrace(sample=np.repeat(np.arange(n), reads), level=zeros, x=x, y=y, face=zeros,
                      weight=np.full(n * reads, 1 / reads, np.float32), num_samples=n,
                      level_sizes=((texture, texture),))  # fmt: skip


def test_lru_inclusion_at_full_associativity_from_1k_to_1g(device):
    """Fully associative LRU: misses never grow with the size; each size matches the oracle; 1 GiB is unbounded."""
    rng = np.random.default_rng(320)
    trace = scattered_trace(rng)
    misses = []
    for size in (1 << k for k in range(10, 31)):  # 1 KB .. 1 GiB, 64-byte lines: 16 .. 2^24 ways
        model = CacheModel(size_bytes=size, line_bytes=64, ways=size // 64, layout="tiled")
        st = simulate_cache(trace, model, image_shape=(32, 32), device=device)
        ref = cache_ref.simulate(trace, size, 64, size // 64, "tiled", "rgba8", (32, 32), "tiles", 1)
        assert counts(st) == oracle_counts(ref), size
        misses.append(st.misses)
    assert misses == sorted(misses, reverse=True) and len(set(misses)) >= 4
    unbounded = simulate_cache(trace, CacheModel(size_bytes=None, line_bytes=64), image_shape=(32, 32), device=device)
    assert misses[-1] == unbounded.misses == unbounded.cold_misses


def test_partitions_do_not_change_the_counts_past_2_31_sets_x_partitions(device):
    """2^22 sets x 1000 partitions: each thread's set range is a 64-bit product."""
    rng = np.random.default_rng(330)
    n = 4096
    x, y = (rng.integers(0, 2048, n).astype(np.int32) for _ in range(2))
    zeros = np.zeros(n, np.int32)
    trace = TexelTrace(sample=np.arange(n), level=zeros, x=x, y=y, face=zeros, weight=np.ones(n, np.float32),
                       num_samples=n, level_sizes=((2048, 2048),))  # fmt: skip
    model = CacheModel(size_bytes=(1 << 22) * 16, line_bytes=16, ways=1, layout="linear", texel_format="rgba32f")
    assert model.sets == 1 << 22
    got = [
        counts(simulate_cache(trace, model, image_shape=(64, 64), device=device, partitions=p)) for p in (1, 2, 1000)
    ]
    assert got[0] == got[1] == got[2]
    assert got[0][0] == n


def recorded_allocations(monkeypatch):
    """Bytes of every Warp array allocated from now on (``warp.empty/zeros/full``)."""
    import warp as wp

    sizes = []
    for name in ("empty", "zeros", "full"):
        real = getattr(wp, name)

        def record(*args, _real=real, **kwargs):
            arr = _real(*args, **kwargs)
            sizes.append(arr.capacity)
            return arr

        monkeypatch.setattr(wp, name, record)
    return sizes


@pytest.mark.parametrize("size,ways", [(4 << 30, 1), (1 << 30, (1 << 30) // 128), (1 << 27, 1 << 20)])
def test_memory_grows_with_the_trace_not_the_model(device, monkeypatch, size, ways):
    """A 16-sample trace of a 64x64 texture under a 4 GiB direct-mapped, 1 GiB fully associative or 2^20-way model."""
    rng = np.random.default_rng(340)
    trace = line_sequence(rng.integers(0, 64, 16), size=(64, 64))
    small = simulate_cache(trace, CacheModel(size_bytes=128 * 128, ways=128), image_shape=(1, 16), device=device)
    sizes = recorded_allocations(monkeypatch)
    st = simulate_cache(trace, CacheModel(size_bytes=size, ways=ways), image_shape=(1, 16), device=device)
    assert counts(st) == counts(small)  # the texture's 128 lines all fit
    assert sum(sizes) < 64 << 10, sizes


def test_morton_screen_order_of_a_long_thin_image():
    """Z-order pads each axis to its own power of two (a 1 x 16384 image is 16384 pixels, not 16384²)."""
    for shape in [(1, 50), (50, 1), (5, 33), (33, 5), (6, 6)]:
        for caches in (1, 2):
            pixels, starts = pixel_order(shape, "morton", caches)
            want = cache_ref.raster(*shape, "morton", caches)
            assert [pixels[starts[c] : starts[c + 1]].tolist() for c in range(caches)] == want
    tracemalloc.start()
    try:
        pixels, _ = pixel_order((1, 16384), "morton", 1)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert pixels.tolist() == list(range(16384))
    assert peak < 4 << 20, peak


def test_numpy_integers_become_ints(device):
    model = CacheModel(size_bytes=np.int64(4096), line_bytes=np.int32(64), ways=np.uint8(2))
    assert all(type(getattr(model, f)) is int for f in ("size_bytes", "line_bytes", "ways"))
    trace = line_sequence([0, 1, 2, 0])
    plain = CacheModel(size_bytes=4096, line_bytes=64, ways=2)
    assert model == plain
    assert simulate_cache(trace, model, image_shape=(1, 4), device=device) == simulate_cache(
        trace, plain, image_shape=(1, 4), device=device
    )


def test_a_transposed_image_shape_is_refused(device):
    rng = np.random.default_rng(350)
    tex = sampling.Texture(rng.random((32, 32, 4)).astype(np.float32))
    uv = rng.random((8, 16, 2)).astype(np.float32)
    trace = sampling.texel_trace(tex, sampling.Sampler(min_filter="linear", mag_filter="linear"), uv, device=device)
    assert trace.grid_shape == (8, 16)
    simulate_cache(trace, CacheModel(), image_shape=(8, 16), device=device)
    with pytest.raises(ValueError, match=r"image_shape: expected the trace's sample grid \(8, 16\)"):
        simulate_cache(trace, CacheModel(), image_shape=(16, 8), device=device)


def test_parse_takes_ascii_digits_and_unbounded():
    for bad in ("３２K", "32K,١٢٨", "32K,128,²"):
        with pytest.raises(ValueError, match="whole number"):
            CacheModel.parse(bad)
    assert CacheModel.parse("unbounded,64") == CacheModel(size_bytes=None, line_bytes=64)
    assert CacheModel.parse("UNBOUNDED,64,-,linear,bc1") == CacheModel(None, 64, None, "linear", "bc1")
    with pytest.raises(ValueError, match="no ways"):
        CacheModel.parse("unbounded,64,2")
    with pytest.raises(ValueError, match="ways"):
        CacheModel(size_bytes=None, ways=4)
    with pytest.raises(ValueError, match="ways"):
        CacheModel(size_bytes=4096, ways=None)


def test_more_sets_than_the_texture_has_lines_is_unbounded(device):
    """268435456K,128,1 (2^31 sets): every line its own set."""
    rng = np.random.default_rng(360)
    trace, img = random_trace(rng, max_rows=10)
    huge = CacheModel.parse("268435456K,128,1")
    assert huge.sets == 1 << 31
    got = simulate_cache(trace, huge, image_shape=img, device=device, partitions=3)
    assert counts(got) == counts(simulate_cache(trace, CacheModel(size_bytes=None), image_shape=img, device=device))


@pytest.mark.parametrize("cache,filters,needle", [
    ("32K,16,2,tiled,rgba8", "bilinear,sat", "the sat configuration"),
    ("32K,4,2,linear,rgba8", "trilinear,trilinear-bc1", "the trilinear-bc1 configuration"),
])  # fmt: skip
def test_compare_checks_every_priced_model_before_any_work(cache, filters, needle, capsys, tmp_path):
    from sampling.cli import main

    out = tmp_path / "never"
    assert main(["compare", "--out", str(out), "--filters", filters, "--cache", cache]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].count("--cache: line_bytes") == 1 and needle in err[0], err
    assert not out.exists()


def test_frame_traffic_names_the_block_format_the_textures_are_stored_in():
    from sampling.report.cost import frame_traffic
    from sampling.report.replay import record_lookups, with_materials
    from sampling.scene import render

    base = render("plane", filter="bilinear", size=(16, 12))
    plain = record_lookups(base)
    bc1 = with_materials(plain, base.scene.with_texel_format("bc1"))
    overrides = {"min_filter": "linear_mipmap_linear", "mag_filter": "linear"}
    assert "texel_format" not in frame_traffic(plain, overrides, (12, 16))
    assert frame_traffic(bc1, overrides, (12, 16), CacheModel(texel_format="bc1"))["texel_format"] == "bc1"
    assert dataclasses.replace(CacheModel(), texel_format="bc1").unit_texels == 4
