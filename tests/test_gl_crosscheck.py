"""texsim's profiles against a real OpenGL driver: Mesa 22.3 llvmpipe and softpipe through EGL.

Each driver renders every case once (one subprocess, tests/gl_harness.py); the same inputs then go
through texsim with the matching profile and through tests/mesa_model.py (the NumPy model the
profile's documentation describes). The bar: float textures with explicit mip levels,
non-anisotropic filters, max abs error <= 1e-5 for llvmpipe and <= 1e-6 for softpipe.

The cases: perspective ground planes at 45, 60, 70 and 85 degrees (rotated in texture space),
magnification and an affine minification, all six GL filters, every wrap mode, LOD bias and
clamps, a 64x64 and a non-power-of-two 37x23 texture; and magnification and a 60 degree plane at
|uv| from 10 to 300 (repeat, mirrored_repeat, clamp_to_edge), where s·37 rounds in float32; and
perspective planes evaluated in float32 (full-mantissa coordinates read per pixel) at |uv| up to
1e3 with every min filter, where s·size − 1/2 rounds on power-of-two sizes too.
Kernels compiled: about 9 lookup kernels and 2 LOD pre-passes per profile (cached by Warp after
the first run).
"""

import functools

import gl_harness as gh
import mesa_model
import numpy as np
import pytest
from requires import unavailable

import sampling

TOLERANCE = {"llvmpipe": 1e-5, "softpipe": 1e-6}
SIZE = 64  # render target 64x64


def _chain(rng: np.random.Generator, w: int, h: int) -> tuple[np.ndarray, ...]:
    """Explicit levels, each independent noise so a wrong level cannot pass."""
    levels = []
    while True:
        levels.append(rng.random((h, w, 4), dtype=np.float32))
        if w == 1 and h == 1:
            return tuple(levels)
        w, h = max(1, w // 2), max(1, h // 2)


@functools.cache
def cases() -> list[tuple[str, gh.GLCase]]:
    rng = np.random.default_rng(8)
    pot, npot = _chain(rng, 64, 64), _chain(rng, 37, 23)
    planes = {
        45: gh.ground_plane_mapping(SIZE, 45, 1.5, origin=(0.5, 0.25), yaw=(0.6, -0.8)),
        60: gh.ground_plane_mapping(SIZE, 60, 2.0, origin=(0.25, 0.75), yaw=(0.8, 0.6)),
        70: gh.ground_plane_mapping(SIZE, 70, 3.0, origin=(0.25, -0.5), yaw=(0.8, 0.6)),
        85: gh.ground_plane_mapping(SIZE, 85, 1.0, origin=(-0.25, 0.5), yaw=(0.96, 0.28), focal=128.0),
    }
    magnify = gh.affine_mapping(SIZE, (0.25, 0.125), (1 / 256, 1 / 1024), (-1 / 1024, 1 / 256))
    minify = gh.affine_mapping(SIZE, (0.5, 0.5), (3 / 64, 1 / 128), (-1 / 128, 5 / 64))
    out = []
    for tex_name, tex in (("64x64", pot), ("37x23", npot)):
        for tilt, mapping in planes.items():
            for flt in ("linear_mipmap_linear", "nearest_mipmap_nearest", "linear_mipmap_nearest",
                        "nearest_mipmap_linear"):
                out.append((f"{tex_name} plane{tilt} {flt}", gh.GLCase(tex, mapping, min_filter=flt)))
        for name, mapping in (("magnify", magnify), ("minify", minify), ("plane60", planes[60])):
            out.append((f"{tex_name} {name} nearest/linear",
                        gh.GLCase(tex, mapping, min_filter="nearest", mag_filter="linear")))
            out.append((f"{tex_name} {name} linear/nearest",
                        gh.GLCase(tex, mapping, min_filter="linear", mag_filter="nearest")))
            out.append((f"{tex_name} {name} linear_mipmap_linear", gh.GLCase(tex, mapping)))
        for ws, wt in (("mirrored_repeat", "clamp_to_border"), ("mirror_clamp_to_edge", "clamp_to_edge")):
            for name, mapping in (("plane70", planes[70]), ("magnify", magnify)):
                out.append((f"{tex_name} {name} {ws}/{wt}", gh.GLCase(
                    tex, mapping, wrap_s=ws, wrap_t=wt, border_color=(0.25, 0.5, 0.75, 1.0))))
        # Far from [0, 1]: |uv| from 10 to 300, where s·37 is no longer exact in float32
        for origin in ((9.3, -10.7), (-40.2, 33.9), (-300.7, 211.3)):
            far = {"magnify": gh.affine_mapping(SIZE, origin, (1 / 256, 1 / 1024), (-1 / 1024, 1 / 256)),
                   "plane60": gh.ground_plane_mapping(SIZE, 60, 2.0, origin=origin, yaw=(0.8, 0.6))}
            for name, mapping in far.items():
                for wrap in ("repeat", "mirrored_repeat", "clamp_to_edge"):
                    for flt, mag in (("linear_mipmap_linear", "linear"), ("nearest_mipmap_nearest", "nearest")):
                        out.append((f"{tex_name} {name} at {origin} {wrap} {flt}", gh.GLCase(
                            tex, mapping, min_filter=flt, mag_filter=mag, wrap_s=wrap, wrap_t=wrap)))
        for kw in ({"lod_bias": 0.3}, {"lod_bias": -0.7}, {"min_lod": 0.75, "max_lod": 2.5}):
            for flt in ("linear_mipmap_linear", "nearest_mipmap_nearest"):
                label = " ".join(f"{k}={v}" for k, v in kw.items())
                out.append((f"{tex_name} plane45 {flt} {label}", gh.GLCase(tex, planes[45], min_filter=flt, **kw)))
    return out


@functools.cache
def rendered(driver: str) -> list[np.ndarray]:
    return gh.render(driver, [case for _, case in cases()])


@pytest.fixture(params=gh.DRIVERS)
def driver(request) -> str:
    reason = gh.unavailable_reason(request.param)
    if reason:
        unavailable(reason)
    return request.param


def texsim_render(case: gh.GLCase, prof: str) -> np.ndarray:
    uv, dx, dy = (a.astype(np.float32) for a in case.mapping.coordinates())
    tex = sampling.Texture(case.levels[0], mip_levels=list(case.levels[1:]))
    sampler = sampling.Sampler(min_filter=case.min_filter, mag_filter=case.mag_filter, wrap_u=case.wrap_s,
                               wrap_v=case.wrap_t, border_color=case.border_color, lod_bias=case.lod_bias,
                               min_lod=case.min_lod, max_lod=case.max_lod, profile=prof)
    return sampling.sample(tex, sampler, uv, dx, dy)


def model_render(case: gh.GLCase, driver: str) -> np.ndarray:
    uv, dx, dy = case.mapping.coordinates()
    return mesa_model.sample(case.levels, uv, dx, dy, min_filter=case.min_filter, mag_filter=case.mag_filter,
                             wrap_s=case.wrap_s, wrap_t=case.wrap_t, lod_bias=case.lod_bias, min_lod=case.min_lod,
                             max_lod=case.max_lod, border_color=case.border_color, driver=driver)


def test_gl_writes_every_pixel(driver):
    for (label, _), img in zip(cases(), rendered(driver), strict=True):
        assert img.shape == (SIZE, SIZE, 4) and np.isfinite(img).all(), label


def test_mesa_model_matches_driver(driver):
    """The documented model of the driver (tests/mesa_model.py) reproduces it on every case."""
    worst = {label: float(np.abs(model_render(case, driver) - img).max())
             for (label, case), img in zip(cases(), rendered(driver), strict=True)}
    bad = {k: v for k, v in worst.items() if v > TOLERANCE[driver]}
    assert not bad, f"model of {driver} off by more than {TOLERANCE[driver]}: {bad}"


def test_profile_matches_driver(driver):
    """The bar: texsim with profile=driver reproduces the driver on float textures."""
    worst = {}
    for (label, case), img in zip(cases(), rendered(driver), strict=True):
        out = texsim_render(case, driver)
        assert np.isfinite(out).all(), label
        worst[label] = float(np.abs(out - img).max())
    bad = {k: v for k, v in worst.items() if v > TOLERANCE[driver]}
    assert not bad, f"texsim profile {driver!r} off by more than {TOLERANCE[driver]}: {bad}"


def test_spec_profile_does_not_match_driver(driver):
    """The bar has teeth: the exact spec path misses both drivers on minified ground planes."""
    misses = 0
    for (label, case), img in zip(cases(), rendered(driver), strict=True):
        if "plane" in label and case.min_filter == "linear_mipmap_linear" and "=" not in label:
            misses += float(np.abs(texsim_render(case, "spec") - img).max()) > 1e-3
    assert misses >= 4


# --------------------------------------------------------------------------------------------
# Coordinates with all 24 mantissa bits: a perspective plane evaluated in float32, as a shader
# does, read per pixel (gl_harness.PixelMapping). Dyadic coordinates cannot show float32 texel
# arithmetic on power-of-two sizes: there s·size is exact, and s·size − 1/2 rounds only where it
# crosses a power of two, which full-mantissa coordinates do.

MIN_FILTERS = ("nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest", "nearest_mipmap_linear",
               "linear_mipmap_linear")
FULL_MANTISSA_ORIGINS = ((0.3, 0.6), (9.3, -7.1), (-40.2, 33.9), (-256.3, 211.3), (999.3, -512.4))


@functools.cache
def full_mantissa_cases() -> list[tuple[str, gh.GLCase]]:
    rng = np.random.default_rng(15)
    out = []
    for levels in (_chain(rng, 64, 64), _chain(rng, 37, 23)):
        sizes = sorted({n for level in levels for n in level.shape[:2]})
        name = f"{levels[0].shape[1]}x{levels[0].shape[0]}"
        for origin in FULL_MANTISSA_ORIGINS:
            for tilt, scale in ((60, 2.0), (75, 3.0)):
                m = gh.float32_plane_mapping(SIZE, tilt, scale, origin=origin, yaw=(0.8, 0.6), tie_free_sizes=sizes)
                for flt in MIN_FILTERS if tilt == 60 else ("linear_mipmap_linear", "nearest_mipmap_linear"):
                    mag = "linear" if flt.startswith("linear") else "nearest"
                    out.append((f"{name} plane{tilt} at {origin} {flt}", gh.GLCase(levels, m, min_filter=flt,
                                                                                   mag_filter=mag)))
            for wrap in ("mirrored_repeat", "clamp_to_edge"):
                for flt, mag in (("linear_mipmap_linear", "linear"), ("nearest_mipmap_nearest", "nearest")):
                    out.append((f"{name} plane60 at {origin} {wrap} {flt}", gh.GLCase(
                        levels, m, min_filter=flt, mag_filter=mag, wrap_s=wrap, wrap_t=wrap)))
    return out


def test_full_mantissa_cases_use_every_bit():
    """The inputs can tell the hypotheses apart: coordinates are not on a coarse dyadic grid."""
    coords = np.concatenate([c.mapping.coord.ravel() for _, c in full_mantissa_cases()])
    low_bit = coords.view(np.int32) & 1
    assert 0.4 < low_bit.mean() < 0.6
    assert np.abs(coords).max() > 990


def test_full_mantissa_coordinates_match_driver(driver):
    """The profile's texel arithmetic on full-mantissa coordinates at |uv| up to 1e3, every min
    filter: llvmpipe forms s·size − 1/2 in float32 on the unreduced s on power-of-two sizes and on
    s − floor(s) on others, softpipe on the unreduced s always.

    softpipe is held to its repeat cases: under mirrored_repeat it differs far out (up to 0.58 at
    |uv| ~ 256 to 1e3 on 64x64) and by ~2e-6 on 37x23 under mirror and clamp wraps (docs/profiles.md).
    """
    cases = [(label, case, img) for (label, case), img in zip(full_mantissa_cases(), rendered_full_mantissa(driver),
                                                              strict=True)
             if driver == "llvmpipe" or case.wrap_s == "repeat"]
    worst = {label: float(np.abs(texsim_render(case, driver) - img).max()) for label, case, img in cases}
    bad = {k: v for k, v in worst.items() if v > TOLERANCE[driver]}
    assert not bad, f"texsim profile {driver!r} off by more than {TOLERANCE[driver]}: {bad}"
    model = {label: float(np.abs(model_render(case, driver) - img).max()) for label, case, img in cases}
    bad = {k: v for k, v in model.items() if v > TOLERANCE[driver]}
    assert not bad, f"model of {driver} off by more than {TOLERANCE[driver]}: {bad}"


def test_full_mantissa_cases_tell_coordinate_models_apart(driver):
    """The bar has teeth here too: the driver's profile with exact texel coordinates misses it."""
    exact = sampling.profile(driver, coords="exact")
    misses = [label for (label, case), img in zip(full_mantissa_cases(), rendered_full_mantissa(driver), strict=True)
              if case.wrap_s == "repeat" and float(np.abs(texsim_render(case, exact) - img).max()) > TOLERANCE[driver]]
    assert len(misses) >= 4, misses


@functools.cache
def rendered_full_mantissa(driver: str) -> list[np.ndarray]:
    return gh.render(driver, [case for _, case in full_mantissa_cases()])


# --------------------------------------------------------------------------------------------
# texture() with the driver's own derivatives: 2x2-quad differences, and the sampler's bias


@functools.cache
def implicit_cases() -> list[tuple[str, gh.GLCase]]:
    rng = np.random.default_rng(9)
    tex = _chain(rng, 64, 64)
    planes = {45: gh.ground_plane_mapping(SIZE, 45, 1.5, origin=(0.5, 0.25), yaw=(0.6, -0.8)),
              70: gh.ground_plane_mapping(SIZE, 70, 3.0, origin=(0.25, -0.5), yaw=(0.8, 0.6))}
    return [(f"plane{tilt} {flt} bias={bias}", gh.GLCase(tex, m, min_filter=flt, lod_bias=bias, lookup="implicit"))
            for tilt, m in planes.items() for flt in ("linear_mipmap_linear", "nearest_mipmap_nearest")
            for bias in (0.0, 0.5, -0.3)]


def quad_derivatives(uv: np.ndarray, dx_row: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-quad differences: ∂/∂x from the quad's row ``dx_row`` (0 or 1), ∂/∂y from its first column."""
    dx, dy = np.empty_like(uv), np.empty_like(uv)
    h, w = uv.shape[:2]
    for b in range(0, h, 2):
        for a in range(0, w, 2):
            dx[b:b + 2, a:a + 2] = uv[b + dx_row, a + 1] - uv[b + dx_row, a]
            dy[b:b + 2, a:a + 2] = uv[b + 1, a] - uv[b, a]
    return dx, dy


def test_implicit_derivatives_match_driver(driver):
    """texture(): llvmpipe takes ∂/∂x from the quad's first row (per_quad_lod on forward differences),
    softpipe from its second row, and both add the sampler's LOD bias."""
    images = gh.render(driver, [case for _, case in implicit_cases()])
    worst = {}
    for (label, case), img in zip(implicit_cases(), images, strict=True):
        uv = case.mapping.coordinates()[0]
        if driver == "llvmpipe":
            dx, dy = np.zeros_like(uv), np.zeros_like(uv)
            dx[:, :-1], dy[:-1] = uv[:, 1:] - uv[:, :-1], uv[1:] - uv[:-1]
            prof = sampling.profile("llvmpipe", per_quad_lod=True)
        else:
            dx, dy = quad_derivatives(uv, dx_row=1)
            prof = sampling.profile("softpipe", bias_under_grad=True)
        tex = sampling.Texture(case.levels[0], mip_levels=list(case.levels[1:]))
        sampler = sampling.Sampler(min_filter=case.min_filter, lod_bias=case.lod_bias, profile=prof)
        out = sampling.sample(tex, sampler, *(a.astype(np.float32) for a in (uv, dx, dy)))
        worst[label] = float(np.abs(out - img).max())
    bad = {k: v for k, v in worst.items() if v > TOLERANCE[driver]}
    assert not bad, f"texture() on {driver}: {bad}"


def test_missing_egl_device_gives_a_reason_to_skip(monkeypatch):
    real_env = gh._worker_env
    monkeypatch.setattr(gh, "_worker_env", lambda d: {**real_env(d), "EGL_PLATFORM": "no-such-platform",
                                                       "LIBGL_DRIVERS_PATH": "/nonexistent"})
    with pytest.raises(gh.GLUnavailableError, match="softpipe"):
        gh._run_worker("softpipe", {"cases": []}, timeout=60.0)


def test_anisotropic_profiles_match_driver(driver):
    """Both drivers' EWA: quad derivatives of the coordinates (also under textureGrad for llvmpipe),
    one level at (int)λ of the clamped minor axis, a 1024-entry Gaussian table.

    softpipe is checked on the 64x64 texture only: on non-square textures (37x23, 64x23, 37x64) it
    differs in position-dependent bands (docs/profiles.md, cause not found).
    """
    rng = np.random.default_rng(10)
    textures = [_chain(rng, 64, 64)] + ([_chain(rng, 37, 23)] if driver == "llvmpipe" else [])
    lookups = ("implicit", "grad") if driver == "llvmpipe" else ("implicit",)
    labelled = [(f"{lv[0].shape[1]}x{lv[0].shape[0]} plane{tilt} aniso={aniso} bias={bias} {lookup}",
                 gh.GLCase(lv, gh.ground_plane_mapping(SIZE, tilt, 2.0, origin=(0.25, -0.5), yaw=(0.8, 0.6)),
                           lookup=lookup, max_anisotropy=aniso, lod_bias=bias))
                for lv in textures for tilt in (45, 70, 85) for aniso in (4.0, 16.0) for bias in (0.0, 0.5)
                for lookup in lookups]
    labelled += [(f"{lv[0].shape[1]}x{lv[0].shape[0]} plane70 aniso=16 at {origin} {lookup}",
                  gh.GLCase(lv, gh.ground_plane_mapping(SIZE, 70, 2.0, origin=origin, yaw=(0.8, 0.6)),
                            lookup=lookup, max_anisotropy=16.0))
                 for lv in textures for origin in ((9.3, -10.7), (-40.2, 33.9)) for lookup in lookups]  # far out
    prof = sampling.profile(driver, bias_under_grad=True)
    worst = {}
    for (label, case), img in zip(labelled, gh.render(driver, [c for _, c in labelled]), strict=True):
        uv = case.mapping.coordinates()[0]
        dx, dy = quad_derivatives(uv, dx_row=0 if driver == "llvmpipe" else 1)
        tex = sampling.Texture(case.levels[0], mip_levels=list(case.levels[1:]))
        sampler = sampling.Sampler(max_anisotropy=case.max_anisotropy, lod_bias=case.lod_bias, profile=prof)
        out, st = sampling.sample(tex, sampler, *(a.astype(np.float32) for a in (uv, dx, dy)), stats=True)
        assert st.texels.min() >= 1
        worst[label] = float(np.abs(out - img).max())
    bad = {k: v for k, v in worst.items() if v > TOLERANCE[driver]}
    assert not bad, f"{driver} anisotropic: {bad}"


def test_harness_cube_maps_follow_table_8_19(driver):
    """The harness's cube-map path, ready for the cube-map cross-check: NEAREST lookups pick the face
    and texel of GL 4.6 Table 8.19 on both drivers (directions with dyadic components)."""
    rng = np.random.default_rng(13)
    size = 16
    levels = [rng.random((6, size >> k, size >> k, 4), dtype=np.float32) for k in range(5)]
    mapping = gh.affine_mapping(SIZE, (0.25, -0.5, 0.75), (1 / 64, 1 / 256, 0), (0, 1 / 64, -1 / 256))
    d = mapping.coordinates()[0]
    img, = gh.render(driver, [gh.GLCase(tuple(levels), mapping, min_filter="nearest", mag_filter="nearest")])
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    face = np.where((ax >= ay) & (ax >= az), np.where(x >= 0, 0, 1),
                    np.where(ay >= az, np.where(y >= 0, 2, 3), np.where(z >= 0, 4, 5)))
    sc = np.choose(face, [-z, z, x, x, x, -x])
    tc = np.choose(face, [-y, -y, z, -z, -y, -y])
    ma = np.choose(face, [ax, ax, ay, ay, az, az])
    i = np.clip(np.floor((sc / ma + 1) / 2 * size).astype(int), 0, size - 1)
    j = np.clip(np.floor((tc / ma + 1) / 2 * size).astype(int), 0, size - 1)
    assert len(np.unique(face)) >= 3  # the sweep crosses face edges
    np.testing.assert_array_equal(img, levels[0][face, j, i])


# --------------------------------------------------------------------------------------------
# cube maps (sampling.sample_cube with the drivers' profiles)


@functools.cache
def cube_cases() -> list[tuple[str, gh.GLCase]]:
    rng = np.random.default_rng(14)
    levels = tuple(rng.random((6, 32 >> k, 32 >> k, 4), dtype=np.float32) for k in range(6))
    maps = {
        "minify": gh.affine_mapping(SIZE, (0.25, -0.5, 0.75), (1 / 16, 1 / 64, 0), (0, 1 / 16, -1 / 64)),
        "oblique": gh.affine_mapping(SIZE, (0.75, 0.125, -0.25), (1 / 512, 1 / 32, 1 / 128), (1 / 64, 0, 1 / 32)),
        "magnify": gh.affine_mapping(SIZE, (0.25, -0.5, 0.75), (1 / 64, 1 / 256, 0), (0, 1 / 64, -1 / 256)),
        "corner": gh.affine_mapping(SIZE, (0.5, 0.5, 0.5), (1 / 128, -1 / 512, 1 / 1024),
                                    (1 / 1024, 1 / 128, -1 / 512)),
    }
    out = []
    for name, m in maps.items():
        for flt, mag in (("linear_mipmap_linear", "linear"), ("nearest_mipmap_nearest", "nearest"),
                         ("linear_mipmap_nearest", "linear"), ("nearest_mipmap_linear", "nearest"),
                         ("linear", "nearest")):
            out.append((f"{name} {flt}", gh.GLCase(levels, m, min_filter=flt, mag_filter=mag)))
        out.append((f"{name} trilinear bias=0.5", gh.GLCase(levels, m, lod_bias=0.5)))
        out.append((f"{name} trilinear not seamless", gh.GLCase(
            levels, m, seamless=False, wrap_s="clamp_to_edge", wrap_t="clamp_to_edge")))
    return out


def face_ties(d: np.ndarray) -> np.ndarray:
    """Directions whose largest |component| is shared: GL leaves the face open, drivers differ."""
    a = np.sort(np.abs(d), axis=-1)
    return a[..., 2] == a[..., 1]


def test_cube_profiles_match_driver(driver):
    """The bar on cube maps: 1e-5 for both drivers (softpipe: λ from the max direction component
    × S/2, the seamless corner texel read across the s edge, face ties x over y over z)."""
    images = gh.render(driver, [case for _, case in cube_cases()])
    worst, ties = {}, 0
    for (label, case), img in zip(cube_cases(), images, strict=True):
        d, ddx, ddy = (a.astype(np.float32) for a in case.mapping.coordinates())
        cube = sampling.CubeMap(case.levels[0], mip_levels=list(case.levels[1:]))
        sampler = sampling.Sampler(min_filter=case.min_filter, mag_filter=case.mag_filter, lod_bias=case.lod_bias,
                                   profile=driver)
        out = sampling.sample_cube(cube, sampler, d, ddx, ddy, seamless=case.seamless)
        ties += int(face_ties(d).sum())
        worst[label] = float(np.abs(out - img).max())
    bad = {k: v for k, v in worst.items() if v > 1e-5}
    assert not bad, f"cube maps on {driver}: {bad}"
    assert ties > 0  # the corner sweep does cross tied directions
