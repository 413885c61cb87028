"""Texel traces under the implementation profiles: rows and weights are the profile's, Σ weight · texel its lookup."""

import dataclasses
import zlib

import numpy as np
import pytest
from trace_ref import (
    check_rows,
    cube_directions,
    random_cube,
    random_texture,
    reconstruct,
    reconstruct_cube,
    weight_sums,
)

import sampling
from sampling.cost import texel_trace, texel_trace_cube

WRAPS = ["repeat", "clamp_to_edge", "mirrored_repeat", "clamp_to_border", "mirror_clamp_to_edge"]
GL_FILTERS = ["nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest", "nearest_mipmap_linear",
              "linear_mipmap_linear"]  # fmt: skip
# Every 2D filter knob at once: rounded bilinear weights and fraction, brilinear, float32 coordinates, even rounding.
CUSTOM = sampling.Profile(weight_bits=4, mip_fraction_bits=3, brilinear=2.0, coords="float32", mip_rounding="even")
PROFILES = {"llvmpipe": "llvmpipe", "softpipe": "softpipe", "hw8": "hw8", "custom": CUSTOM}
ATOL = 2e-6


def lookups(rng, shape=(6, 8)):
    """A grid of uv in [-40, 40) (softpipe's float32 coordinates drift there), 2x magnified to 32x minified."""
    uv = (rng.random(shape + (2,)) * 80 - 40).astype(np.float32)
    scale = np.exp2(rng.uniform(-1, 5, shape + (1,))) / 16
    return uv, *((rng.normal(size=shape + (2,)) * scale).astype(np.float32) for _ in range(2))


def check_profile_trace(device, texture, sampler, uv, dx=None, dy=None, **kwargs):
    """The trace's invariants, and Σ weight · texel against the lookup before the profile's output rounding."""
    trace = texel_trace(texture, sampler, uv, dx, dy, device=device, **kwargs)
    border = sampler.border_color
    catmull_rom = [f for f in (sampler.min_filter, sampler.mag_filter) if f.texel_filter_is_cubic and not f.is_bspline]
    check_rows(trace, uv.size // 2, border=True, signed=bool(catmull_rom))  # Catmull-Rom has negative lobes
    np.testing.assert_allclose(weight_sums(trace), 1.0, rtol=0, atol=1e-6)
    got = reconstruct(trace, texture, border)
    prof = sampler.profile
    # output_bits rounds the result, not a texel: the weights reproduce the lookup without that rounding.
    unrounded = dataclasses.replace(sampler, profile=prof.replace(output_bits=0))
    # stats=True as below: without output rounding the two lookups are the same kernel, compiled once
    before, _ = sampling.sample(texture, unrounded, uv, dx, dy, stats=True, device=device, **kwargs)
    before = before.reshape(got.shape)
    np.testing.assert_allclose(got, before, rtol=0, atol=ATOL)
    after, stats = sampling.sample(texture, sampler, uv, dx, dy, stats=True, device=device, **kwargs)
    step = 0.5 / (2**prof.output_bits - 1) if prof.output_bits else 0.0
    np.testing.assert_allclose(got, after.reshape(got.shape), rtol=0, atol=step + ATOL)
    np.testing.assert_array_equal(np.bincount(trace.sample, minlength=trace.num_samples), stats.texels.ravel())
    return trace


# Every wrap on u under two profiles and every profile with two or three wraps on u (wrap_v drawn at
# random), not all 20 pairs: each pair is two kernels to compile.
@pytest.mark.parametrize(("profile", "wrap"), [
    (p, WRAPS[(i + k) % 5]) for i, p in enumerate(PROFILES) for k in ((0, 2, 3) if i % 2 else (0, 2))])  # fmt: skip
def test_profile_wraps(device, profile, wrap):
    rng = np.random.default_rng(zlib.crc32(f"profile {profile} {wrap}".encode()))
    texture = random_texture(rng, 16, 12, 3)
    mag = str(rng.choice(["nearest", "linear"]))
    sampler = sampling.Sampler(min_filter=str(rng.choice(GL_FILTERS)), mag_filter=mag, wrap_u=wrap,
                               wrap_v=str(rng.choice(WRAPS)), border_color=(0.9, 0.2, 0.4, 1.0),
                               lod_bias=float(rng.uniform(-1, 1)), profile=PROFILES[profile])  # fmt: skip
    check_profile_trace(device, texture, sampler, *lookups(rng))


@pytest.mark.parametrize("min_filter", GL_FILTERS)
@pytest.mark.parametrize("profile", ["softpipe", "custom"])  # the knobs that move texels and weights (REPEAT)
def test_profile_filters(device, profile, min_filter):
    rng = np.random.default_rng(zlib.crc32(f"profile filters {profile} {min_filter}".encode()))
    texture = random_texture(rng, 32, 8, 2)
    sampler = sampling.Sampler(min_filter=min_filter, mag_filter="linear", profile=PROFILES[profile])
    trace = check_profile_trace(device, texture, sampler, *lookups(rng))
    if sampling.Filter[min_filter.upper()].uses_mipmaps:
        assert trace.level.max() > 0


@pytest.mark.parametrize("profile", ["llvmpipe", "hw8"])
def test_profile_explicit_lod(device, profile):
    """textureLod: llvmpipe rounds λ half to even there (no pre-pass), hw8's fraction bits act on the given λ."""
    rng = np.random.default_rng(zlib.crc32(f"profile lod {profile}".encode()))
    texture = random_texture(rng, 16, 16, 1)
    sampler = sampling.Sampler(min_filter="linear_mipmap_nearest", profile=profile, max_lod=3.25)
    uv = rng.random((40, 2)).astype(np.float32)
    lod = np.concatenate([rng.uniform(-1, 5, 36), [0.5, 1.5, 2.5, 3.5]]).astype(np.float32)  # ties
    check_profile_trace(device, texture, sampler, uv, lod=lod)


def test_weight_bits_move_the_taps(device):
    """With 2 weight bits a bilinear tap's weights are multiples of 1/4: the trace shows the profile's weights."""
    texture = sampling.Texture(np.zeros((8, 8), np.float32))
    sampler = sampling.Sampler(min_filter="linear", mag_filter="linear", profile=sampling.Profile(weight_bits=2))
    trace = texel_trace(texture, sampler, np.array([[0.3, 0.55]], np.float32), device=device)  # fractions .9, .9
    np.testing.assert_array_equal(trace.weight * 16, np.round(trace.weight * 16))
    assert list(zip(trace.x.tolist(), trace.y.tolist(), strict=True)) == [(1, 3), (2, 3), (1, 4), (2, 4)]
    np.testing.assert_array_equal(trace.weight, [0.0, 0.0, 0.0, 1.0])  # 0.9 rounds to 1: the whole tap moves


@pytest.mark.filterwarnings("ignore:profile:RuntimeWarning")  # hw8's filter knobs have no cube variant
@pytest.mark.parametrize("seamless", [True, False])
@pytest.mark.parametrize("profile", ["softpipe", "llvmpipe", "hw8"])
def test_cube_profiles(device, profile, seamless):
    """A profile's cube corner (softpipe: one texel across the s edge) and face ties, λ from its LOD knobs."""
    rng = np.random.default_rng(zlib.crc32(f"cube profile {profile} {seamless}".encode()))
    cube = random_cube(rng, 8, 3)
    sampler = sampling.Sampler(min_filter=str(rng.choice(GL_FILTERS[2:])), mag_filter="linear", profile=profile)
    d, dx, dy = cube_directions(rng, 70)
    trace = texel_trace_cube(cube, sampler, d, dx, dy, seamless=seamless, device=device)
    expected, _ = sampling.sample_cube(cube, sampler, d, dx, dy, seamless=seamless, stats=True, device=device)
    check_rows(trace, 70, faces=6)
    np.testing.assert_allclose(reconstruct_cube(trace, cube), expected, rtol=0, atol=ATOL)
    sums = weight_sums(trace)
    np.testing.assert_allclose(sums[:-1], 1.0, rtol=0, atol=1e-6)
    assert sums[-1] == 0


def test_cube_corner_knob(device):
    """At a seamless corner GL reads three texels for the missing one, softpipe one: the traces differ there."""
    rng = np.random.default_rng(11)
    cube = random_cube(rng, 4, 1)
    d = np.array([[1.0, 1.0, 1.0]], np.float32)
    rows = {}
    for profile in ("spec", "softpipe"):
        sampler = sampling.Sampler(min_filter="linear", mag_filter="linear", profile=profile)
        trace = texel_trace_cube(cube, sampler, d, device=device)
        np.testing.assert_allclose(reconstruct_cube(trace, cube), sampling.sample_cube(cube, sampler, d, device=device),
                                   rtol=0, atol=ATOL)  # fmt: skip
        rows[profile] = trace.rows
    assert rows == {"spec": 6, "softpipe": 4}  # one corner tap of four: 3 texels (GL) or 1 (softpipe)


@pytest.mark.parametrize(("wrap", "size"), [(w, (32, 16)) for w in WRAPS] + [("repeat", (24, 20))])
@pytest.mark.parametrize("variant", ["llvmpipe", "softpipe"])
def test_driver_ewa(device, variant, wrap, size):
    """Powers of two and not: llvmpipe wraps REPEAT differently off powers of two."""
    rng = np.random.default_rng(zlib.crc32(f"driver ewa {variant} {wrap} {size}".encode()))
    texture = random_texture(rng, *size, 3)
    min_filter = "linear_mipmap_linear" if variant == "softpipe" else str(rng.choice(GL_FILTERS[2:]))
    border = (0.9, 0.2, 0.4, 1.0)
    sampler = sampling.Sampler(min_filter=min_filter, wrap_u=wrap, wrap_v=str(rng.choice(WRAPS)), profile=variant,
                               max_anisotropy=8.0, border_color=border, lod_bias=float(rng.uniform(-1, 1)))
    uv = (rng.random((48, 2)) * 3 - 1).astype(np.float32)
    scale = np.exp2(rng.uniform(-3, 7, (48, 1))) / 16  # up to past the last level (softpipe: NEAREST there)
    dx = (rng.normal(size=(48, 2)) * scale).astype(np.float32)
    dy = (dx[:, ::-1] * [1, -1] / np.exp2(rng.uniform(0, 5, (48, 1)))).astype(np.float32)  # up to 32:1
    dx[:2] = dy[:2] = 0  # zero derivatives: λ is the lowest allowed
    trace = texel_trace(texture, sampler, uv, dx, dy, device=device)
    expected, stats = sampling.sample(texture, sampler, uv, dx, dy, stats=True, device=device)
    check_rows(trace, 48, border=True)
    # The lookup divides a float32 sum of up to a few hundred weighted texels: float32 rounding of each term.
    np.testing.assert_allclose(reconstruct(trace, texture, border), expected, rtol=0, atol=ATOL)
    np.testing.assert_allclose(weight_sums(trace), 1.0, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(np.bincount(trace.sample, minlength=48), stats.texels)
    assert stats.texels.max() > 16 and (trace.level > 0).any()


# Equal and Gaussian probe weights, each under one of the two profiles (an anisotropic kernel is among
# the largest to compile).
@pytest.mark.parametrize(("scheme", "profile"), [("gl", "hw8"), ("feline", "custom")])
def test_probe_schemes_under_a_profiles_knobs(device, scheme, profile):
    """A profile without a driver's filter runs the sampler's probes, each under its knobs (per-quad λ for hw8)."""
    rng = np.random.default_rng(zlib.crc32(f"probes {scheme} {profile}".encode()))
    texture = random_texture(rng, 24, 20, 3)
    sampler = sampling.Sampler(max_anisotropy=8.0, anisotropy=scheme, profile=PROFILES[profile])
    uv, dx, _ = lookups(rng)
    dy = (dx[..., ::-1] * np.float32([-0.1, 0.1])).astype(np.float32)  # 10:1 footprints
    trace = check_profile_trace(device, texture, sampler, uv, dx, dy)
    assert np.bincount(trace.sample).max() > 32  # several probes of several texels


@pytest.mark.parametrize("kind", ["cubic", "bspline"])
def test_cubic_filters_under_a_profiles_knobs(device, kind):
    rng = np.random.default_rng(zlib.crc32(f"cubic {kind}".encode()))
    texture = random_texture(rng, 24, 20, 3)
    sampler = sampling.Sampler(min_filter=f"{kind}_mipmap_linear", mag_filter=kind, profile="hw8")
    check_profile_trace(device, texture, sampler, *lookups(rng))
