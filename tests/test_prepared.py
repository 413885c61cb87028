"""Prepared lookups (``sampling.prepare`` / ``prepare_cube``): the same results as the plain calls, checked once."""

import numpy as np
import pytest

import sampling
from sampling import Sampler, Texture

TRILINEAR = Sampler(min_filter="linear_mipmap_linear", mag_filter="linear")


def _uv_inputs(rng, n=3000):
    uv = rng.uniform(-1.3, 2.7, (n, 2)).astype(np.float32)  # all 24 mantissa bits in use
    scale = 10.0 ** rng.uniform(-4, -1, (n, 1))
    dx, dy = ((rng.normal(size=(n, 2)) * scale).astype(np.float32) for _ in range(2))
    return uv, dx, dy


def _same(a, b):
    (ca, sa), (cb, sb) = a, b
    np.testing.assert_array_equal(ca, cb)
    for name in ("lod", "probes", "texels", "levels"):
        np.testing.assert_array_equal(getattr(sa, name), getattr(sb, name))


def test_prepared_2d_matches_plain_calls(device):
    rng = np.random.default_rng(11)
    tex = Texture(rng.random((64, 32, 4), dtype=np.float32))
    uv, dx, dy = _uv_inputs(rng)
    prepared = sampling.prepare(uv, dx, dy, device=device)
    for _ in range(2):  # the second call reuses the device arrays of the first
        _same(sampling.sample(tex, TRILINEAR, prepared, stats=True, device=device),
              sampling.sample(tex, TRILINEAR, uv, dx, dy, stats=True, device=device))  # fmt: skip
    arrays = dict(prepared.inputs.device_arrays)
    sampling.sample(tex, TRILINEAR, prepared, device=device)
    assert all(prepared.inputs.device_arrays[k] is v for k, v in arrays.items()) and arrays
    lods = rng.uniform(-1, 6, uv.shape[0]).astype(np.float32)
    _same(sampling.sample(tex, TRILINEAR, sampling.prepare(uv, lod=lods, device=device), stats=True, device=device),
          sampling.sample(tex, TRILINEAR, uv, lod=lods, stats=True, device=device))  # fmt: skip


def test_prepared_outputs_are_reused_only_when_released(device, monkeypatch):
    """A repeated lookup writes into the previous one's buffers only once its results are dropped."""
    import sampling.lookup.outputs as outputs_module
    from sampling._buffers import POISON

    rng = np.random.default_rng(14)
    tex = Texture(rng.random((64, 32, 4), dtype=np.float32))
    uv, dx, dy = _uv_inputs(rng)
    prepared = sampling.prepare(uv, dx, dy, device=device)
    nearest = Sampler(min_filter="nearest", mag_filter="nearest")
    held = sampling.sample(tex, TRILINEAR, prepared, stats=True, device=device)
    kept = (held[0].copy(), held[1].lod.copy(), held[1].texels.copy())
    other = sampling.sample(tex, nearest, prepared, stats=True, device=device)
    assert not np.shares_memory(held[0], other[0])
    for a, b in zip((held[0], held[1].lod, held[1].texels), kept, strict=True):
        np.testing.assert_array_equal(a, b)  # the second lookup left the held results alone
    _same(other, sampling.sample(tex, nearest, uv, dx, dy, stats=True, device=device))
    address = other[0].__array_interface__["data"][0]
    ref = other[0].copy()
    del held, other
    again = sampling.sample(tex, nearest, prepared, stats=True, device=device)
    assert again[0].__array_interface__["data"][0] == address  # released: the same buffers again
    np.testing.assert_array_equal(again[0], ref)
    del again
    assert POISON.enabled
    monkeypatch.setattr(outputs_module, "parallel_launch", lambda *args, **kwargs: None)
    skipped = sampling.sample(tex, nearest, prepared, device=device)
    assert np.isnan(skipped).all()  # reused buffers are poisoned again before each launch


def test_prepared_cube_matches_plain_calls(device):
    rng = np.random.default_rng(12)
    cube = sampling.CubeMap(rng.random((6, 32, 32, 4), dtype=np.float32))
    n = 3000
    d = rng.normal(size=(n, 3)).astype(np.float32)
    d[:3] = 0.0  # the zero direction: zeros, no probe
    dx, dy = ((rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-4, -1, (n, 1))).astype(np.float32) for _ in range(2))
    prepared = sampling.prepare_cube(d, dx, dy, device=device)
    for sampler in (TRILINEAR, Sampler(min_filter="nearest", mag_filter="nearest")):
        _same(sampling.sample_cube(cube, sampler, prepared, stats=True, device=device),
              sampling.sample_cube(cube, sampler, d, dx, dy, stats=True, device=device))  # fmt: skip


def test_prepare_refuses_what_sample_refuses():
    rng = np.random.default_rng(13)
    uv, dx, dy = _uv_inputs(rng, 16)
    tex = Texture(rng.random((8, 8, 4), dtype=np.float32))
    bad = uv.copy()
    bad[3, 1] = np.nan
    messages = []
    for call in (lambda: sampling.sample(tex, TRILINEAR, bad, dx, dy), lambda: sampling.prepare(bad, dx, dy)):
        with pytest.raises(ValueError) as err:
            call()
        messages.append(str(err.value))
    assert messages[0] == messages[1] and messages[0].startswith("uv:")
    with pytest.raises(ValueError, match="duv_dy: shape"):
        sampling.prepare(uv, dx, dy[:5])
    with pytest.raises(ValueError, match="give both derivatives"):
        sampling.prepare(uv, dx)
    with pytest.raises(ValueError, match="direction: expected shape"):
        sampling.prepare_cube(uv)
    prepared = sampling.prepare(uv, dx, dy)
    with pytest.raises(ValueError, match="duv_dx: the prepared uv carry"):
        sampling.sample(tex, TRILINEAR, prepared, dx, dy)
    with pytest.raises(ValueError, match="precision: the uv were prepared in float32"):
        sampling.sample(tex, TRILINEAR, prepared, precision="float64")
    with pytest.raises(TypeError, match="direction: prepared with sampling.prepare,"):
        sampling.sample_cube(sampling.CubeMap(np.ones((6, 4, 4, 3), np.float32)), TRILINEAR, prepared)
    # Derivatives that overflow float32 in texel units of this texture, though not of a smaller one.
    huge = sampling.prepare(uv, np.full_like(dx, 1e37), dy)
    sampling.sample(Texture(np.ones((1, 1, 4), np.float32)), TRILINEAR, huge)
    with pytest.raises(ValueError, match="duv_dx: \\|derivative\\|"):
        sampling.sample(Texture(np.ones((64, 64, 4), np.float32)), TRILINEAR, huge)
