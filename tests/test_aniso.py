"""Anisotropic filtering against a float64 NumPy model of ARB_texture_filter_anisotropic / Vulkan."""

import glref
import numpy as np
import pytest

from sampling import Sampler, Texture, sample

SCHEMES = ["gl", "vulkan", "ellipse"]
BORDER = (0.1, 0.2, 0.3, 1.0)


def _levels(tex):
    chain = tex.mipmaps()
    return [chain.level(k).astype(np.float64) for k in range(chain.num_levels)]


def aniso_model(levels, uv, dx, dy, scheme, max_aniso, bias, min_filter, mag_filter, wrap_u, wrap_v):
    """Float64 model written from the spec formulas (per sample, plain loops)."""
    h, w, _ = levels[0].shape
    size = np.array([w, h], float)
    out = np.zeros((len(uv), levels[0].shape[2]))
    probes = np.zeros(len(uv), int)
    for k in range(len(uv)):
        n, lam, d = glref.aniso_probe_plan(dx[k], dy[k], size, scheme, max_aniso, bias)
        offsets = np.arange(1, n + 1) / (n + 1) - 0.5
        pts = uv[k] + offsets[:, None] * d
        c = glref.gl_sample(levels, pts, np.full(n, lam), min_filter, mag_filter, wrap_u, wrap_v, BORDER)
        out[k] = c.mean(axis=0)
        probes[k] = n
    return out, probes


def _random_lookups(rng, n, max_ratio=40.0):
    uv = rng.uniform(-1.5, 2.5, (n, 2))
    angle = rng.uniform(0, 2 * np.pi, n)
    major = 10.0 ** rng.uniform(-2.3, -0.3, n)
    ratio = 10.0 ** rng.uniform(0, np.log10(max_ratio), n)
    skew = rng.uniform(-0.3, 0.3, n)
    e1 = np.stack([np.cos(angle), np.sin(angle)], -1)
    e2 = np.stack([-np.sin(angle + skew), np.cos(angle + skew)], -1)
    swap = rng.random(n) < 0.5
    a, b = major[:, None] * e1, (major / ratio)[:, None] * e2
    return uv, np.where(swap[:, None], b, a), np.where(swap[:, None], a, b)


FILTER_WRAPS = [("linear_mipmap_linear", "repeat"), ("nearest_mipmap_nearest", "mirrored_repeat"),
                ("linear_mipmap_nearest", "clamp_to_border")]


# Each scheme under two of the three per-probe filter and wrap pairs, each pair under two schemes (every
# case is a float64 anisotropic kernel to compile).
@pytest.mark.parametrize(("scheme", "min_filter", "wrap"),
                         [(s, *FILTER_WRAPS[(i + k) % 3]) for i, s in enumerate(SCHEMES) for k in (0, 1)])
def test_matches_numpy_model(scheme, min_filter, wrap, device):
    rng = np.random.default_rng(SCHEMES.index(scheme) * 7 + len(min_filter))
    tex = Texture(rng.random((23, 37, 3)).astype(np.float32))
    uv, dx, dy = _random_lookups(rng, 400)
    sampler = Sampler(min_filter=min_filter, mag_filter="nearest", wrap_u=wrap, wrap_v=wrap, lod_bias=0.3,
                      border_color=BORDER, max_anisotropy=12.5, anisotropy=scheme)  # fmt: skip
    got, st = sample(tex, sampler, uv, dx, dy, stats=True, precision="float64", device=device)
    want, probes = aniso_model(_levels(tex), uv, dx, dy, scheme, 12.5, 0.3, min_filter, "nearest", wrap, wrap)
    np.testing.assert_array_equal(st.probes, probes)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    assert probes.max() > 4 and (probes == 1).any()


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_isotropic_footprint_is_exactly_trilinear(scheme, precision):
    rng = np.random.default_rng(11)
    tex = Texture(rng.random((64, 64, 4)).astype(np.float32))
    n = 500
    uv = rng.uniform(0, 1, (n, 2))
    p, q = rng.normal(size=(2, n)) * 10.0 ** rng.uniform(-3, -0.5, n)
    dx = np.stack([p, q], -1)
    dy = np.stack([-q, p], -1)  # |dx| == |dy| exactly on a square texture
    tri = sample(tex, Sampler(), uv, dx, dy, precision=precision)
    aniso, st = sample(tex, Sampler(max_anisotropy=16, anisotropy=scheme), uv, dx, dy, stats=True, precision=precision)
    np.testing.assert_array_equal(aniso, tri)
    assert (st.probes == 1).all()


@pytest.mark.parametrize("scheme", SCHEMES)
def test_probe_count_grows_with_ratio_and_caps(scheme):
    tex = Texture(np.zeros((256, 256), np.float32))
    ratios = np.array([1.0, 1.5, 2.0, 3.7, 8.0, 15.2, 16.0, 23.0, 100.0])
    minor = 4.0 / 256
    dx = np.stack([ratios * minor, np.zeros_like(ratios)], -1)
    dy = np.stack([np.zeros_like(ratios), np.full_like(ratios, minor)], -1)
    _, st = sample(tex, Sampler(max_anisotropy=16, anisotropy=scheme), np.full((9, 2), 0.5), dx, dy, stats=True)
    np.testing.assert_array_equal(st.probes, np.minimum(np.ceil(ratios), 16))
    assert np.all(np.diff(st.probes) >= 0)
    # λ' = log2(Pmax / N) (GL) or log2(Pmax / η) (Vulkan)
    pmax = ratios * 4.0
    div = np.minimum(ratios, 16) if scheme == "vulkan" else np.minimum(np.ceil(ratios), 16)
    np.testing.assert_allclose(st.lod, np.log2(pmax / div), rtol=1e-6)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_zero_minor_axis_uses_max_anisotropy(scheme):
    tex = Texture(np.zeros((64, 64), np.float32))
    dx = np.array([[0.3, 0.0], [0.2, 0.2]])
    dy = np.array([[0.0, 0.0], [0.1, 0.1]])  # a zero column; parallel columns
    _, st = sample(tex, Sampler(max_anisotropy=8, anisotropy=scheme), np.full((2, 2), 0.5), dx, dy, stats=True)
    # GL and Vulkan see only the derivative lengths (ratio 2 for the parallel pair); the exact
    # ellipse of parallel columns is a line (minor axis 0).
    np.testing.assert_array_equal(st.probes, [8, 8 if scheme == "ellipse" else 2])


def test_magnified_footprint_takes_one_probe():
    tex = Texture(np.random.default_rng(0).random((64, 64)).astype(np.float32))
    dx = np.array([[0.9 / 64, 0.0]])
    dy = np.array([[0.0, 0.05 / 64]])  # ratio 18 but ρ < 1 texel: magnification
    got, st = sample(tex, Sampler(max_anisotropy=16), np.array([[0.3, 0.6]]), dx, dy, stats=True)
    assert st.probes[0] == 1 and st.levels[0] == 1 and st.texels[0] == 4
    np.testing.assert_array_equal(got, sample(tex, Sampler(), np.array([[0.3, 0.6]]), dx, dy))


@pytest.mark.parametrize("scheme", SCHEMES)
def test_probes_lie_inside_the_footprint(scheme):
    """NEAREST probes on a texture that is 1 exactly on the texels the footprint parallelogram covers."""
    rng = np.random.default_rng(21)
    W = 256
    for _ in range(20):
        centre = rng.uniform(0.3, 0.7, 2)
        angle, skew = rng.uniform(0, 2 * np.pi), rng.uniform(-0.4, 0.4)
        major, ratio = rng.uniform(8, 60) / W, rng.uniform(2, 30)
        dx = major * np.array([[np.cos(angle), np.sin(angle)]])
        dy = major / ratio * np.array([[-np.sin(angle + skew), np.cos(angle + skew)]])
        if rng.random() < 0.5:
            dx, dy = dy, dx
        s = np.linspace(-0.5, 0.5, 801)
        a, b = np.meshgrid(s, s)
        pts = centre + a.reshape(-1, 1) * dx + b.reshape(-1, 1) * dy
        mask = np.zeros((W, W), np.float32)
        mask[np.floor(pts[:, 1] * W).astype(int), np.floor(pts[:, 0] * W).astype(int)] = 1.0
        tex = Texture(mask)
        sampler = Sampler(min_filter="nearest", mag_filter="nearest", max_anisotropy=16, anisotropy=scheme)
        got, st = sample(tex, sampler, centre[None], dx, dy, stats=True, precision="float64")
        assert got[0, 0] == 1.0, (scheme, st.probes)
        assert st.probes[0] > 1


def test_unknown_scheme_is_rejected():
    with pytest.raises(ValueError, match="anisotropy"):
        Sampler(max_anisotropy=4, anisotropy="nvidia")
