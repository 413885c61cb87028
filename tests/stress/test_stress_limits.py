"""Work limits and extreme-but-finite arguments: capped probe counts, texel bounds, tiny directions.

Each test pins one input that used to give a silently wrong or non-finite result; the hypothesis
tests draw the whole class (any finite value of the argument) so the next member is caught too.
docs/stability.md lists the limits.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sampling
from sampling import Sampler, Texture
from sampling.environment.cubemap import CubeMap
from sampling.sample_cube import sample_cube
from sampling.sampler import MAX_ANISOTROPY_PROBES, MAX_EWA_TEXELS

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
SCHEMES = ["gl", "vulkan", "ellipse"]
C0 = np.float32(0.7)


def log_floats(lo_exp: float, hi_exp: float):
    """Finite floats spread over orders of magnitude: 10**x, x in [lo_exp, hi_exp]."""
    return st.floats(lo_exp, hi_exp).map(lambda x: float(10.0**x))


# ---- max_anisotropy: a capped probe count, summed so that a constant stays constant ------------


def _line_footprint(n: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lookups whose minor axis is 0: every scheme takes max_anisotropy probes (before the cap)."""
    uv = np.tile(np.array([[0.3, 0.4]], np.float32), (n, 1))
    dx = np.tile(np.array([[0.5, 0.0]], np.float32), (n, 1))
    return uv, dx, np.zeros_like(dx)


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("max_aniso", [2.0**31, 2.0**40, 1e7, 3.0e38])
def test_probe_count_is_capped_and_a_constant_stays_constant(scheme, max_aniso):
    """N >= 2^31 wrapped to −2^31 (colour −0.0); N = 1e7 summed 1e7 float32 probes (0.634 for 0.7)."""
    tex = Texture(np.full((64, 64, 1), C0))
    uv, dx, dy = _line_footprint()
    got, st_ = sampling.sample(tex, Sampler(max_anisotropy=max_aniso, anisotropy=scheme), uv, dx, dy, stats=True)
    assert (st_.probes == MAX_ANISOTROPY_PROBES).all()
    np.testing.assert_allclose(got, C0, rtol=1e-6, atol=0)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_cube_probe_count_is_capped(scheme):
    cube = CubeMap(np.full((6, 16, 16, 1), C0))
    d = np.array([[1.0, 0.2, 0.3]], np.float32)
    ddx = np.array([[0.0, 0.5, 0.0]], np.float32)
    got, st_ = sample_cube(cube, Sampler(max_anisotropy=2.0**40, anisotropy=scheme), d, ddx, np.zeros_like(ddx),
                           stats=True)  # fmt: skip
    assert (st_.probes == MAX_ANISOTROPY_PROBES).all()
    np.testing.assert_allclose(got, C0, rtol=1e-6, atol=0)


@SETTINGS
@given(max_aniso=log_floats(0.0, 38.5), scheme=st.sampled_from(SCHEMES), minor=st.sampled_from([0.0, 1e-6, 0.01]),
       seed=st.integers(0, 2**32 - 1))  # fmt: skip
def test_any_max_anisotropy_gives_a_bounded_probe_count(max_aniso, scheme, minor, seed):
    """Property: for every finite max_anisotropy, 1 <= N <= the cap and a constant texture stays constant."""
    rng = np.random.default_rng(seed)
    tex = Texture(np.full((32, 32, 1), C0))
    n = 3
    ang = rng.uniform(0, 2 * np.pi, n)
    dx = (np.stack([np.cos(ang), np.sin(ang)], -1) * 0.5).astype(np.float32)
    dy = (np.stack([-np.sin(ang), np.cos(ang)], -1) * minor).astype(np.float32)
    uv = rng.uniform(-3, 3, (n, 2)).astype(np.float32)
    got, st_ = sampling.sample(tex, Sampler(max_anisotropy=max_aniso, anisotropy=scheme), uv, dx, dy, stats=True)
    assert ((st_.probes >= 1) & (st_.probes <= MAX_ANISOTROPY_PROBES)).all()
    np.testing.assert_allclose(got, C0, rtol=1e-6, atol=0)


# ---- ewa_max_texels: an integer the kernels can hold ----------------------------------------------


@pytest.mark.parametrize("value", [2**31, 2**32, 2**40, MAX_EWA_TEXELS + 1])
def test_ewa_max_texels_beyond_the_limit_is_rejected(value):
    """2^32 and 2^40 wrapped to 32 bits (NaN for every lookup), 2^31 to a negative bound (the last level)."""
    with pytest.raises(ValueError, match=rf"^ewa_max_texels: expected an integer in \[1, {MAX_EWA_TEXELS}\]"):
        Sampler(min_filter="ewa", ewa_max_texels=value)
    with pytest.raises(ValueError, match="^filter: .*ewa_max_texels: "):  # the scene file's filter dict
        from sampling.scene.render import sampler_overrides

        sampler_overrides({"min_filter": "ewa", "ewa_max_texels": value})


def test_ewa_max_texels_at_the_limit_works_in_both_kernels():
    rng = np.random.default_rng(5)
    s = Sampler(min_filter="ewa", ewa_max_texels=MAX_EWA_TEXELS)
    tex = Texture(np.full((16, 16), C0))
    uv = rng.random((4, 2)).astype(np.float32)
    d = np.tile(np.array([[0.3, 0.0]], np.float32), (4, 1))
    np.testing.assert_allclose(sampling.sample(tex, s, uv, d, d[:, ::-1].copy()), C0, rtol=1e-6)
    cube = CubeMap(np.full((6, 8, 8, 1), C0))
    dirs = rng.normal(size=(4, 3)).astype(np.float32)
    np.testing.assert_allclose(sample_cube(cube, s, dirs, d[:, [0, 1, 1]], d[:, [1, 0, 1]]), C0, rtol=1e-6)


# ---- derivatives that pass validation give finite colours in range ------------------------------

FLT_MAX = float(np.finfo(np.float32).max)
FOOTPRINT_SAMPLERS = [Sampler(min_filter="ewa", max_anisotropy=16.0), Sampler(min_filter="sat"), Sampler()] + [
    Sampler(max_anisotropy=16.0, anisotropy=s) for s in SCHEMES]  # fmt: skip


def test_ewa_with_parallel_derivatives_near_flt_max_is_finite():
    """Each component 0.7·FLT_MAX texels: the ellipse's major axis (1.4·FLT_MAX) overflowed to inf, NaN colours."""
    tex = Texture(np.random.default_rng(1).random((64, 64)).astype(np.float32))
    v = np.array([[0.7 * FLT_MAX / 64] * 2], np.float32)
    got = sampling.sample(tex, Sampler(min_filter="ewa"), [[0.3, 0.4]], v, v)
    assert np.isfinite(got).all()
    last = tex.mipmaps().level(tex.mipmaps().num_levels - 1)  # a footprint this large reads the 1x1 level
    np.testing.assert_allclose(got, last.reshape(1, -1), rtol=1e-5)


@SETTINGS
@given(sampler=st.sampled_from(FOOTPRINT_SAMPLERS), log_len=st.one_of(st.floats(-40, 39), st.floats(37.8, 38.6)),
       ratio=st.one_of(st.just(1.0), st.floats(0, 1.5)),
       parallel=st.booleans(), seed=st.integers(0, 2**32 - 1))  # fmt: skip
def test_derivatives_that_pass_validation_give_finite_colours_in_range(sampler, log_len, ratio, parallel, seed):
    """Property: derivatives of any length and shape up to the float32 limit are rejected (naming the
    argument) or give finite colours within the texels' range."""
    rng = np.random.default_rng(seed)
    data = rng.random((16, 24, 2)).astype(np.float32)
    tex = Texture(data)
    n = 4
    ang = rng.uniform(0, 2 * np.pi, n)
    rot = np.stack([np.cos(ang), np.sin(ang)], -1)
    length = 10.0**log_len / 24
    dx = rot * length
    dy = dx * ratio if parallel else np.stack([-rot[:, 1], rot[:, 0]], -1) * length * ratio
    with np.errstate(over="ignore", under="ignore"):
        dx, dy = dx.astype(np.float32), dy.astype(np.float32)
    if not (np.isfinite(dx).all() and np.isfinite(dy).all()):
        return
    uv = rng.uniform(-2, 3, (n, 2)).astype(np.float32)
    try:
        got = sampling.sample(tex, sampler, uv, dx, dy)
    except ValueError as exc:
        assert str(exc).startswith(("duv_dx: ", "duv_dy: "))
        return
    assert np.isfinite(got).all()
    assert got.min() >= data.min() - 1e-5 and got.max() <= data.max() + 1e-5


# ---- cube maps: tiny or huge directions with any derivatives --------------------------------------

CUBE_SAMPLERS = [Sampler(min_filter="ewa", max_anisotropy=16.0), Sampler()] + [
    Sampler(max_anisotropy=16.0, anisotropy=s) for s in SCHEMES]  # fmt: skip


def _cube(seed: int = 3) -> tuple[CubeMap, np.ndarray]:
    faces = np.random.default_rng(seed).random((6, 16, 16, 3)).astype(np.float32)
    return CubeMap(faces), faces


@pytest.mark.parametrize("sampler", CUBE_SAMPLERS, ids=["ewa", "trilinear", *SCHEMES])
@pytest.mark.parametrize(
    "d,ddx,ddy",
    [((-1e-38, 1e-38, 0.0), (0.0, 0.0, 0.0), (0.3, -0.7, 0.2)),
     ((1e-20, 1e-20, 1e-20), (1e20, 1e20, 1e20), (1e20, -1e20, 3e19))],
    ids=["tiny_dir", "tiny_dir_huge_derivatives"],
)  # fmt: skip
def test_cube_tiny_directions_with_large_derivatives_are_finite(sampler, d, ddx, ddy):
    """∂(s, t) = ∂dir / |ma| overflowed float32 (1e37-1e40 face widths): NaN colours; float64 was fine."""
    cube, faces = _cube()
    args = [np.array([v], np.float32) for v in (d, ddx, ddy)]
    got = sample_cube(cube, sampler, *args)
    want = sample_cube(cube, sampler, *args, precision="float64")
    assert np.isfinite(got).all() and faces.min() <= got.min() and got.max() <= faces.max()
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-5)


@SETTINGS
@given(sampler=st.sampled_from(CUBE_SAMPLERS), dir_exp=st.floats(-38, 38), d_exp=st.floats(-38, 38),
       seed=st.integers(0, 2**32 - 1))  # fmt: skip
def test_cube_any_direction_and_derivative_scale_gives_finite_colours(sampler, dir_exp, d_exp, seed):
    """Property: directions and derivatives of any float32 scale (independently) give colours in range."""
    rng = np.random.default_rng(seed)
    cube, faces = _cube()
    n = 4
    d, ddx, ddy = rng.normal(size=(3, n, 3))
    with np.errstate(over="ignore", under="ignore"):
        d = (d * 10.0**dir_exp).astype(np.float32)
        ddx, ddy = ((g * 10.0**d_exp).astype(np.float32) for g in (ddx, ddy))
    ddy[0] = 0.0
    got = sample_cube(cube, sampler, d, ddx, ddy)
    assert np.isfinite(got).all()
    assert faces.min() - 1e-6 <= got.min() and got.max() <= faces.max() + 1e-6


# ---- profiles: hugely minified footprints read the last level; derivatives are checked ------------

DRIVER_PROFILES = ["llvmpipe", "softpipe", "hw8"]


def _levels_texture(size: int = 64) -> Texture:
    """Every level a different constant (level k = (k + 1) / 8, in [0, 1] for hw8's unorm output)."""
    from sampling.mipmap import level_sizes

    levels = [np.full((h, w, 1), (k + 1.0) / 8, np.float32) for k, (w, h) in enumerate(level_sizes(size, size))]
    return Texture(levels[0], mip_levels=levels[1:])


@pytest.mark.parametrize("profile", ["llvmpipe", "softpipe"])
@pytest.mark.parametrize("magnitude", [5e17, 1e20, 1e30, 5e36])
def test_profiles_read_the_last_level_when_hugely_minified(profile, magnitude):
    """llvmpipe's ρ² overflowed float32 from |d| = 5e17 on 64² (λ = −inf, clamped to −1000: level 0)."""
    tex = _levels_texture()
    q = tex.mipmaps().num_levels - 1
    d = np.array([[magnitude, 0.0], [magnitude, magnitude]], np.float32)
    uv = np.full((2, 2), 0.3, np.float32)
    got, st_ = sampling.sample(tex, Sampler(profile=profile), uv, d, d[:, ::-1].copy(), stats=True)
    assert (st_.lod >= q).all(), st_.lod
    np.testing.assert_allclose(got, (q + 1.0) / 8, rtol=1e-6)


@pytest.mark.parametrize("profile", DRIVER_PROFILES)
def test_profiled_lookups_check_derivatives_in_texel_units(profile):
    tex = Texture(np.zeros((23, 37)))
    d = np.array([[1e37, 0.0]], np.float32)  # 1e37 · 37 texels > 3.4e38
    with pytest.raises(ValueError, match="^duv_dx: .*exceeds the float32 range"):
        sampling.sample(tex, Sampler(profile=profile), [[0.5, 0.5]], d, np.zeros((1, 2), np.float32))


@SETTINGS
@given(profile=st.sampled_from(DRIVER_PROFILES), log_len=st.floats(-30, 38.5), ratio=st.floats(0, 1),
       seed=st.integers(0, 2**32 - 1))  # fmt: skip
def test_profile_lambda_follows_the_spec_at_every_scale(profile, log_len, ratio, seed):
    """Property: a profile's λ is the spec's within its approximations (ρ up to 1 level, log2 < 0.1), or
    both are past the last level; the colour is then the last level's."""
    rng = np.random.default_rng(seed)
    tex = _levels_texture()
    q = tex.mipmaps().num_levels - 1
    n = 4
    ang = rng.uniform(0, 2 * np.pi, n)
    rot = np.stack([np.cos(ang), np.sin(ang)], -1)
    dx = (rot * 10.0**log_len / 64).astype(np.float32)
    dy = (np.stack([-rot[:, 1], rot[:, 0]], -1) * 10.0**log_len / 64 * ratio).astype(np.float32)
    uv = rng.uniform(-2, 3, (n, 2)).astype(np.float32)
    shape = (1, n, 2)  # a 1xN grid (hw8's per-quad λ needs one)
    args = [a.reshape(shape) for a in (uv, dx, dy)]
    try:
        got, st_ = sampling.sample(tex, Sampler(profile=profile), *args, stats=True)
    except ValueError as exc:
        assert str(exc).startswith(("duv_dx: ", "duv_dy: "))
        return
    _, spec = sampling.sample(tex, Sampler(), *args, stats=True)
    beyond = spec.lod >= q + 1
    assert (st_.lod[beyond] >= q).all()
    np.testing.assert_allclose(got[beyond], (q + 1.0) / 8, rtol=0, atol=0.51 / 255)  # hw8: 8-bit output
    if profile != "hw8":  # hw8's per-quad λ is the quad's first sample's
        near = ~beyond & (spec.lod > -20)
        assert (np.abs(st_.lod[near] - spec.lod[near]) <= 1.1).all()


# ---- lat-long and sphere maps: any direction length ----------------------------------------------

ENV_KINDS = ["latlong", "sphere"]


def _env(kind: str):
    from sampling.environment.latlong import LatLongMap, SphereMap

    data = np.random.default_rng(8).random((16, 32 if kind == "latlong" else 16, 3)).astype(np.float32)
    if kind == "latlong":
        return LatLongMap(data), sampling.sample_latlong
    return SphereMap(data), sampling.sample_sphere


@pytest.mark.parametrize("kind", ENV_KINDS)
@pytest.mark.parametrize("scale", [1e-300, 1e-310, 1e160, 1e300])
def test_env_maps_give_the_same_colour_at_any_direction_length(kind, scale):
    """|d| <= 1e-300 (squares underflow to 0) or >= 1e160 (overflow): another direction's colour."""
    env, lookup = _env(kind)
    rng = np.random.default_rng(4)
    d = rng.normal(size=(16, 3))
    g = rng.normal(size=(16, 3)) * 0.01
    want = lookup(env, None, d, g, g[:, ::-1].copy())
    np.testing.assert_allclose(lookup(env, None, d * scale, g * scale, g[:, ::-1] * scale), want, rtol=0, atol=1e-6)
    np.testing.assert_allclose(lookup(env, None, d * scale), lookup(env, None, d), rtol=0, atol=1e-6)


@SETTINGS
@given(kind=st.sampled_from(ENV_KINDS), scale_exp=st.floats(-300, 307), seed=st.integers(0, 2**32 - 1))
def test_env_lookups_depend_on_the_direction_only(kind, scale_exp, seed):
    """Property: scaling a direction and its derivatives together changes nothing (down to 1e-300:
    float64 denormals below that are other directions)."""
    env, lookup = _env(kind)
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(4, 3))
    g = rng.normal(size=(4, 3)) * 0.02
    k = 10.0**scale_exp
    got = lookup(env, None, d * k, g * k, g[:, ::-1] * k)
    np.testing.assert_allclose(got, lookup(env, None, d, g, g[:, ::-1].copy()), rtol=0, atol=1e-6)


@pytest.mark.parametrize("kind", ENV_KINDS)
def test_env_errors_name_the_callers_arguments(kind):
    """The 2D lookup's messages named duv_dx, which a lat-long caller never passed."""
    env, lookup = _env(kind)
    with pytest.raises(ValueError, match="^ddir_dx: min_filter='ewa' needs the derivatives"):
        lookup(env, Sampler(min_filter="ewa"), [[0.0, 0.0, 1.0]])
    tiny = np.array([[1e-300, 0.0, 1e-300]])
    got = lookup(env, None, tiny, [[1e10, 1e10, 0.0]], [[0.0, 1e10, 1e10]])  # a huge footprint: finite
    assert np.isfinite(got).all()


# ---- finite values beyond float32: rejected (user values) or saturated (filter overshoot) ---------

BEYOND = [1e39, -1e39, 1e300]


@pytest.mark.parametrize("value", BEYOND)
def test_border_color_beyond_float32_is_rejected(value):
    with pytest.raises(ValueError, match=r"^border_color: expected 4 finite floats.*float32 range"):
        Sampler(border_color=(value, 0.0, 0.0, 1.0))


@pytest.mark.parametrize("value", [1e17, 1e20, 3e38])
def test_srgb_float_texels_that_decode_beyond_float32_are_rejected(value):
    """((x + 0.055)/1.055)^2.4 of 1e20 is 1e48: inf texels."""
    data = np.full((2, 2, 3), 0.5, np.float32)
    data[0, 0, 0] = value
    with pytest.raises(ValueError, match=r"^data: sRGB decoding .*float32 range"):
        Texture(data, color_space="srgb")
    data[0, 0, 0] = 1e16  # decodes to 1.5e38: still finite
    assert np.isfinite(Texture(data, color_space="srgb").data).all()


@pytest.mark.parametrize(
    "make",
    [lambda v: sampling.scene.materials.Mirror(tint=(v, 1.0, 1.0)),
     lambda v: sampling.scene.materials.Diffuse(albedo=(0.5, v, 0.5)),
     lambda v: sampling.scene.materials.ColorBackground(color=(0.0, 0.0, v)),
     lambda v: sampling.scene.materials.Environment(intensity=v),
     lambda v: sampling.scene.materials.Environment(fallback_color=(v, 0.0, 0.0))],
    ids=["tint", "albedo", "background", "intensity", "fallback_color"],
)  # fmt: skip
def test_scene_values_beyond_float32_are_rejected(make):
    """The renderer's float32 images turned 1e39 into inf pixels."""
    import sampling.scene.materials  # noqa: F401 - the lambdas above reach it as an attribute

    with pytest.raises(ValueError, match=r"^(tint|albedo|color|intensity|fallback_color)(\[\d\])?: .*float32 range"):
        make(1e39)
    make(1e30)  # large but representable: accepted


@SETTINGS
@given(exp=st.floats(30, 308), sign=st.sampled_from([1.0, -1.0]), seed=st.integers(0, 2**32 - 1))
def test_lanczos_levels_stay_finite_for_any_float32_texels(exp, sign, seed):
    """Property: Lanczos ringing past FLT_MAX saturates there; the levels stay finite."""
    rng = np.random.default_rng(seed)
    flt_max = np.finfo(np.float32).max
    data = (np.clip(rng.choice([-1.0, 1.0], (16, 16)) * sign * 10.0**exp, -flt_max, flt_max)).astype(np.float32)
    chain = Texture(data).mipmaps("lanczos")
    for k in range(chain.num_levels):
        assert np.isfinite(chain.level(k)).all()


# ---- the reference model at any coordinate --------------------------------------------------------

REF_WRAPS = ["repeat", "mirrored_repeat", "clamp_to_edge", "clamp_to_border", "mirror_clamp_to_edge"]


def _equivalent_coordinate(u: np.ndarray, wrap: str) -> np.ndarray:
    """A small coordinate that addresses the same texels as u under ``wrap`` (exact in float64)."""
    if wrap == "repeat":
        return u - np.floor(u)
    if wrap == "mirrored_repeat":
        return u - 2 * np.floor(u / 2)
    return np.clip(u, -2.0, 2.0)


@pytest.mark.parametrize("wrap", REF_WRAPS)
def test_reference_bilinear_at_huge_coordinates(wrap):
    """|u|·W > 9.2e18 overflowed int64 texel indices: 3.7e30 for texels in [0, 1]."""
    from sampling.reference import bilinear_level0

    data = np.random.default_rng(6).random((8, 16, 2))
    u = np.array([1e19 + 2048.0, -3e30, 1.5e300, -7.25e18, 0.3])
    uv = np.stack([u, np.full_like(u, 0.4)], -1)
    got = bilinear_level0(data, uv, (wrap, wrap), border=(0.25, 0.5))
    small = np.stack([_equivalent_coordinate(u, wrap), uv[:, 1]], -1)
    np.testing.assert_allclose(got, bilinear_level0(data, small, (wrap, wrap), border=(0.25, 0.5)), rtol=0, atol=1e-12)


@SETTINGS
@given(wrap=st.sampled_from(REF_WRAPS), u=st.floats(-1e300, 1e300), v=st.floats(-1e300, 1e300))
def test_reference_bilinear_stays_in_the_texel_range(wrap, u, v):
    """Property: the reference's bilinear lookup is a convex combination of texels (and border) anywhere."""
    from sampling.reference import bilinear_level0

    data = np.random.default_rng(7).random((5, 7, 1))
    got = bilinear_level0(data, np.array([[u, v]]), (wrap, wrap), border=(0.5,))
    assert np.isfinite(got).all() and min(data.min(), 0.5) - 1e-12 <= got.min() <= got.max() <= 1.0
