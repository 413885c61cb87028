"""Feline and the EWA probes (Gaussian-weighted probes on the major axis) against float64 NumPy models."""

import feline_ref
import numpy as np
import pytest
from test_aniso import _random_lookups  # the same random footprints as the equal-weight schemes' test

from sampling import Sampler, Texture, sample, sample_cube

SCHEMES = ["feline", "ewa_probes"]
BORDER = (0.1, 0.2, 0.3, 1.0)


def _levels(tex):
    chain = tex.mipmaps()
    return [chain.level(k).astype(np.float64) for k in range(chain.num_levels)]


# Every per-probe filter and wrap pair once, and GL's blend under both schemes (each case is a float64
# anisotropic kernel to compile).
@pytest.mark.parametrize(("scheme", "min_filter", "wrap"), [
    ("feline", "linear_mipmap_linear", "repeat"), ("ewa_probes", "linear_mipmap_linear", "repeat"),
    ("feline", "linear_mipmap_nearest", "clamp_to_border"),
    ("ewa_probes", "nearest_mipmap_linear", "mirrored_repeat")])  # fmt: skip
def test_matches_numpy_model(scheme, min_filter, wrap, device):
    rng = np.random.default_rng([SCHEMES.index(scheme), len(min_filter), len(wrap)])
    tex = Texture(rng.random((23, 37, 3)).astype(np.float32))
    uv, dx, dy = _random_lookups(rng, 300)
    sampler = Sampler(min_filter=min_filter, mag_filter="nearest", wrap_u=wrap, wrap_v=wrap, lod_bias=0.3,
                      border_color=BORDER, max_anisotropy=12.5, anisotropy=scheme)  # fmt: skip
    got, st = sample(tex, sampler, uv, dx, dy, stats=True, precision="float64", device=device)
    want, probes, lam = feline_ref.weighted_sample(_levels(tex), uv, dx, dy, scheme, 12.5, 0.3, min_filter, "nearest",
                                                   wrap, wrap, BORDER)  # fmt: skip
    assert np.isfinite(got).all() and np.isfinite(st.lod).all()  # every poisoned element written
    np.testing.assert_array_equal(st.probes, probes)
    np.testing.assert_allclose(st.lod, lam, rtol=0, atol=1e-6)  # stats hold λ as float32
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    assert probes.max() == 12 and (probes == 1).any() and len(np.unique(probes)) > 5
    assert (st.texels >= st.probes).all() and (st.texels <= 8 * st.probes).all()


@pytest.mark.parametrize("scheme", SCHEMES)
def test_float32_takes_the_same_probes_as_float64(scheme):
    rng = np.random.default_rng(5 + SCHEMES.index(scheme))
    tex = Texture(rng.random((64, 48, 4)).astype(np.float32))
    uv, dx, dy = _random_lookups(rng, 600, max_ratio=100.0)
    sampler = Sampler(max_anisotropy=16, anisotropy=scheme)
    c32, s32 = sample(tex, sampler, uv, dx, dy, stats=True)
    c64, s64 = sample(tex, sampler, uv, dx, dy, stats=True, precision="float64")
    np.testing.assert_array_equal(s32.probes, s64.probes)
    np.testing.assert_allclose(c32, c64, atol=2e-5)


def _axis_aligned(a_texels, b_texels, size=64):
    """One lookup whose ellipse has semi-axes a (along u) and b (along v) texels on a size² texture."""
    return np.array([[0.5, 0.5]]), np.array([[a_texels / size, 0.0]]), np.array([[0.0, b_texels / size]])


@pytest.mark.parametrize(
    "a, b, cap, probes, lam",
    [(3.0, 1.5, 16, 3, np.log2(1.5)), (10.0, 2.0, 16, 9, 1.0), (20.0, 1.0, 16, 16, np.log2(40 / 17)),
     (5.0, 5.0, 16, 1, np.log2(5.0)), (8.0, 0.0, 4, 4, np.log2(16 / 5))],
)  # fmt: skip
def test_feline_probe_count_and_level(a, b, cap, probes, lam):
    """N = round(2a/b − 1) capped (b grows to 2a/(N + 1) when capped), λ' = log2 b (the paper's formulas)."""
    tex = Texture(np.random.default_rng(0).random((64, 64, 1)).astype(np.float32))
    uv, dx, dy = _axis_aligned(a, b)
    _, st = sample(tex, Sampler(max_anisotropy=cap, anisotropy="feline"), uv, dx, dy, stats=True, precision="float64")
    assert st.probes[0] == probes
    np.testing.assert_allclose(st.lod[0], lam, atol=1e-6)


def test_ewa_probes_count_grows_with_eccentricity_and_caps():
    tex = Texture(np.random.default_rng(0).random((64, 64, 1)).astype(np.float32))
    counts = []
    for ratio in (1.0, 1.5, 2.0, 4.0, 8.0, 16.0, 64.0):
        uv, dx, dy = _axis_aligned(32.0, 32.0 / ratio)
        _, st = sample(tex, Sampler(max_anisotropy=16, anisotropy="ewa_probes"), uv, dx, dy, stats=True)
        counts.append(int(st.probes[0]))
    assert counts[0] == 1 and counts == sorted(counts) and counts[-1] == 16
    assert all(c % 2 == 1 for c in counts if c < 16) and counts[2] > 1  # symmetric about the centre until the cap


@pytest.mark.parametrize("scheme", SCHEMES)
def test_constant_texture_stays_constant_with_1024_probes(scheme):
    tex = Texture(np.full((32, 32, 4), 0.3, np.float32))
    uv, dx, dy = _axis_aligned(3000.0, 0.0, size=32)
    out, st = sample(tex, Sampler(max_anisotropy=1e6, anisotropy=scheme), uv, dx, dy, stats=True)
    assert st.probes[0] == 1024
    np.testing.assert_allclose(out, 0.3, rtol=1e-6)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_magnified_footprint_takes_one_mag_probe(scheme):
    tex = Texture(np.random.default_rng(2).random((16, 16, 3)).astype(np.float32))
    uv, dx, dy = _axis_aligned(0.5, 0.05, size=16)
    s = Sampler(max_anisotropy=16, anisotropy=scheme)
    got, st = sample(tex, s, uv, dx, dy, stats=True)
    plain = sample(tex, Sampler(), uv, dx, dy)
    assert st.probes[0] == 1 and st.texels[0] == 4
    np.testing.assert_array_equal(got, plain)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_cube_lookups_match_reference(scheme, device):
    from test_cube_sample import distinct_cube, random_dirs

    rng = np.random.default_rng([7, SCHEMES.index(scheme)])
    cube, levels = distinct_cube(rng, 16)
    d = random_dirs(rng, 200)
    r = np.linalg.norm(d, axis=1, keepdims=True)
    major = r * 2.0 ** rng.uniform(-7, -2, size=(len(d), 1))
    ratio = 2.0 ** rng.uniform(0, 5, size=(len(d), 1))
    ddx, ddy = rng.normal(size=d.shape) * major, rng.normal(size=d.shape) * major / ratio
    sampler = Sampler(max_anisotropy=8.0, anisotropy=scheme, lod_bias=0.25)
    got, st = sample_cube(cube, sampler, d, ddx, ddy, stats=True, precision="float64", device=device)
    want, probes, lam = feline_ref.cube_weighted_sample(levels, d, ddx, ddy, scheme, 8.0, 0.25,
                                                        "linear_mipmap_linear", "linear", True)  # fmt: skip
    assert np.isfinite(got).all()
    # ∂(s, t) of the reference are finite differences: N can round the other way near a boundary
    same = st.probes == probes
    assert same.mean() > 0.95 and (probes > 1).mean() > 0.2
    np.testing.assert_allclose(st.lod[same], lam[same], atol=1e-5)
    np.testing.assert_allclose(got[same], want[same], atol=1e-5)


def _plane_errors(schemes, raster_name="checkerboard"):
    """{name: (box RMSE, Gaussian RMSE, texels per pixel)} on a 32x32 plane seen at 80-85°."""
    from sampling.procedural import checkerboard
    from sampling.reference import TiltedPlane, reference

    plane = TiltedPlane(width=32, height=32, tile=4.0)  # the 64x64 plane's footprints at half the pixels
    raster = checkerboard(8).raster(256)
    truths = [reference(raster, plane.uv, (32, 32), pixel_filter=pf, samples=24) for pf in ("box", "gaussian")]
    x, y = plane.pixel_centres()
    uv, (gx, gy) = plane.uv(x, y), plane.derivatives(x, y)
    tex = Texture(raster)
    out = {}
    for name, kw in schemes.items():
        img, st = sample(tex, Sampler(**kw), uv, gx, gy, stats=True)
        out[name] = tuple(float(np.sqrt(np.mean((img - t.image) ** 2))) for t in truths) + (float(st.texels.mean()),)
    return out


def test_gaussian_truth_ordering_on_a_grazing_plane():
    """Feline beats GL's probes against the Gaussian truth; EWA probes get half way to EWA at <= 1.5x its texels."""
    e = _plane_errors({"gl": dict(max_anisotropy=16), "ewa": dict(min_filter="ewa", max_anisotropy=16),
                       "feline": dict(max_anisotropy=16, anisotropy="feline"),
                       "ewa_probes": dict(max_anisotropy=16, anisotropy="ewa_probes")})  # fmt: skip
    assert e["feline"][1] < e["gl"][1], e
    assert e["ewa_probes"][1] < 0.5 * (e["gl"][1] + e["ewa"][1]), e
    assert e["ewa_probes"][2] <= 1.5 * e["ewa"][2], e


def test_ewa_probes_choice_of_moments_against_the_gaussian_truth(monkeypatch):
    """The truncated Gaussian's variance K (EWA's weight) beats the untruncated Gaussian's 1/4 (NumPy model)."""
    from sampling.procedural import checkerboard
    from sampling.reference import TiltedPlane, reference

    plane = TiltedPlane(width=24, height=24, tile=2.0 * 64 / 24)
    raster = checkerboard(8).raster(256)
    truth = reference(raster, plane.uv, (24, 24), pixel_filter="gaussian", samples=24).image
    x, y = plane.pixel_centres()
    uv, gx, gy = (a.reshape(-1, 2) for a in (plane.uv(x, y), *plane.derivatives(x, y)))
    levels = _levels(Texture(raster))
    errors, truncated = {}, feline_ref.K_EWA
    for k in (truncated, 0.25):
        monkeypatch.setattr(feline_ref, "K_EWA", k)
        img, _, _ = feline_ref.weighted_sample(levels, uv, gx, gy, "ewa_probes", 16, 0.0, "linear_mipmap_linear",
                                               "linear", "repeat", "repeat", BORDER)  # fmt: skip
        errors[k] = float(np.sqrt(np.mean((img.reshape(truth.shape) - truth) ** 2)))
    assert errors[truncated] < 0.6 * errors[0.25], errors


def test_compare_has_the_approximations_and_exact_names_select_one():
    from sampling.report.configs import select_configs

    assert [c.name for c in select_configs("ewa")] == ["ewa"]
    assert [c.name for c in select_configs("approx")] == ["feline16", "ewa-probes16"]
    assert [c.name for c in select_configs("bicubic")] == ["cubic", "bspline"]
    for c in select_configs("feline16,ewa-probes16,cubic,bspline"):
        c.make_sampler()  # each is a valid Sampler


def test_render_filter_names_match_compare():
    from sampling.report.configs import select_configs
    from sampling.scene.render import sampler_overrides

    for name in ("feline16", "ewa-probes16", "cubic", "bspline"):
        assert sampler_overrides(name) == select_configs(name)[0].sampler, name
    with pytest.raises(ValueError, match="feline<N>"):
        sampler_overrides("feline")
