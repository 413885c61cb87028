"""EWA against a float64 NumPy model of Heckbert's filter with PBRT-v4's level blend."""

import glref
import numpy as np
import pytest

from sampling import Sampler, Texture, sample

ALPHA = 2.0


def _levels(tex):
    chain = tex.mipmaps()
    return [chain.level(k).astype(np.float64) for k in range(chain.num_levels)]


def _ellipse(level, s, t, a, b):
    """Centre (texel-index units), quadratic form M (x^T M x < 1 inside) and bbox half-extents."""
    h, w, _ = level.shape
    ak, bk = a * [w, h], b * [w, h]
    # J J^T of the axes plus the unit reconstruction circle; the ellipse is x^T (JJ^T + I)^-1 x < 1
    cov = np.outer(ak, ak) + np.outer(bk, bk) + np.eye(2)
    M = np.linalg.inv(cov)
    half = np.sqrt(np.diag(cov))  # extent of an ellipse x^T cov^-1 x <= 1 along each axis
    return np.array([s * w - 0.5, t * h - 0.5]), M, half


def _box(centre, half):
    lo = np.ceil(centre - half).astype(int)
    hi = np.floor(centre + half).astype(int)
    return lo, hi, (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1)


def ewa_level_model(level, s, t, a, b, wrap, max_texels, border=(0, 0, 0, 0)):
    centre, M, half = _ellipse(level, s, t, a, b)
    lo, hi, count = _box(centre, half)
    if count > max_texels:  # the documented clip at the last level
        side = int(np.floor(np.sqrt(max_texels)))
        start = np.floor(centre + 0.5).astype(int) - (side - 1) // 2
        lo, hi = np.maximum(lo, start), np.minimum(hi, start + side - 1)
    ii, jj = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
    off = np.stack([ii.ravel() - centre[0], jj.ravel() - centre[1]], -1)
    r2 = np.einsum("ni,ij,nj->n", off, M, off)
    inside = r2 < 1
    wgt = np.exp(-ALPHA * r2[inside]) - np.exp(-ALPHA)
    texels = glref.fetch(level, ii.ravel()[inside], jj.ravel()[inside], wrap, wrap, border)
    return (wgt[:, None] * texels).sum(0) / wgt.sum(), int(inside.sum()), wgt


def ewa_model(levels, uv, dx, dy, max_aniso, bias, wrap, max_texels=4096):
    h, w, _ = levels[0].shape
    size = np.array([w, h], float)
    q = len(levels) - 1
    out, lods, texels, coarser = [], [], [], []
    for k in range(len(uv)):
        J = np.array([[dx[k, 0] * w, dy[k, 0] * w], [dx[k, 1] * h, dy[k, 1] * h]])
        U, S, _ = np.linalg.svd(J)
        major, minor = S[0], max(S[1], S[0] / max_aniso)
        a = major * U[:, 0] / size
        b = minor * np.array([-U[1, 0], U[0, 0]]) / size
        lam = max(glref.final_lambda(np.log2(minor) if minor > 0 else -np.inf, bias, -1000, 1000), 0.0)
        d, f = (q, 0.0) if lam >= q else (int(np.floor(lam)), lam - np.floor(lam))
        pushed = 0
        while d < q and _box(*_ellipse(levels[d], *uv[k], a, b)[::2])[2] > max_texels:
            d, pushed = d + 1, pushed + 1
        f = 0.0 if d >= q else f
        c, n, _ = ewa_level_model(levels[d], *uv[k], a, b, wrap, max_texels)
        if f > 0:
            c2, n2, _ = ewa_level_model(levels[d + 1], *uv[k], a, b, wrap, max_texels)
            c, n = (1 - f) * c + f * c2, n + n2
        out.append(c)
        lods.append(d + f)
        texels.append(n)
        coarser.append(pushed)
    return np.array(out), np.array(lods), np.array(texels), np.array(coarser)


def _lookups(rng, n, texels=(37, 23)):
    uv = rng.uniform(-1, 2, (n, 2))
    dx = rng.normal(size=(n, 2)) * 10.0 ** rng.uniform(-2.5, -0.5, (n, 1))
    dy = rng.normal(size=(n, 2)) * 10.0 ** rng.uniform(-2.5, -0.5, (n, 1))
    return uv, dx, dy


@pytest.mark.parametrize("wrap", ["repeat", "mirrored_repeat", "clamp_to_edge"])
@pytest.mark.parametrize("max_aniso", [1.0, 8.0, 32.0])
def test_matches_numpy_model(wrap, max_aniso, device):
    rng = np.random.default_rng(int(max_aniso) + len(wrap))
    tex = Texture(rng.random((23, 37, 3)).astype(np.float32))
    uv, dx, dy = _lookups(rng, 300)
    sampler = Sampler(min_filter="ewa", wrap_u=wrap, wrap_v=wrap, max_anisotropy=max_aniso, lod_bias=0.2)
    got, st = sample(tex, sampler, uv, dx, dy, stats=True, precision="float64", device=device)
    want, lods, texels, coarser = ewa_model(_levels(tex), uv, dx, dy, max_aniso, 0.2, wrap)
    np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-7)  # SVD vs closed-form axes
    np.testing.assert_allclose(st.lod, lods, rtol=1e-6)
    np.testing.assert_array_equal(st.texels, texels)
    np.testing.assert_array_equal(st.coarser, coarser)
    assert (st.probes == 1).all() and set(np.unique(st.levels)) <= {1, 2}


def test_float32_kernel_close_to_float64():
    rng = np.random.default_rng(2)
    tex = Texture(rng.random((64, 64, 4)).astype(np.float32))
    uv, dx, dy = _lookups(rng, 2000)
    s = Sampler(min_filter="ewa", max_anisotropy=16)
    np.testing.assert_allclose(sample(tex, s, uv, dx, dy), sample(tex, s, uv, dx, dy, precision="float64"), atol=2e-3)


def test_weights_non_negative_and_normalised():
    """By linearity, the lookup of a one-texel delta texture is that texel's normalised weight."""
    rng = np.random.default_rng(4)
    n, W = 40, 8
    uv = rng.uniform(0, 1, (n, 2))
    ang = rng.uniform(0, np.pi, n)
    dx = np.stack([np.cos(ang), np.sin(ang)], -1) * rng.uniform(0.5, 3, (n, 1)) / W
    dy = np.stack([-np.sin(ang), np.cos(ang)], -1) * rng.uniform(0.2, 0.6, (n, 1)) / W
    sampler = Sampler(min_filter="ewa", max_anisotropy=16)
    total = np.zeros(n)
    weights = []
    for k in range(0, W * W, 4):  # four deltas per texture, one per channel
        data = np.zeros((W * W, 4), np.float32)
        data[np.arange(k, k + 4), np.arange(4)] = 1.0
        got = sample(Texture(data.reshape(W, W, 4)), sampler, uv, dx, dy, precision="float64")
        weights.append(got)
        total += got.sum(axis=1)
    weights = np.concatenate(weights, axis=1)
    assert weights.min() >= 0.0
    np.testing.assert_allclose(total, 1.0, rtol=1e-12)
    assert (weights > 0).sum(axis=1).min() > 1  # each lookup spreads over several texels


def test_model_weights_are_heckbert_gaussian():
    level = np.zeros((16, 16, 1))
    _, _, w = ewa_level_model(level, 0.5, 0.5, np.array([0.2, 0.05]), np.array([-0.01, 0.04]), "repeat", 4096)
    assert (w >= 0).all() and (w <= 1 - np.exp(-ALPHA)).all()


@pytest.mark.parametrize("scheme", ["ewa", "ellipse"])
def test_rotation_by_90_degrees_on_a_symmetric_texture(scheme):
    rng = np.random.default_rng(9)
    base = rng.random((32, 32)).astype(np.float64)
    sym = base + np.rot90(base, 1) + np.rot90(base, 2) + np.rot90(base, 3)  # invariant under rot90
    tex = Texture((sym / 4).astype(np.float32))
    n = 300
    uv, dx, dy = _lookups(rng, n)
    uv = rng.uniform(0.1, 0.9, (n, 2))

    def rot(p):  # 90° about the texture centre, the way np.rot90 turns data[j, i]
        return np.stack([p[..., 1], -p[..., 0]], -1)

    sampler = (Sampler(min_filter="ewa", max_anisotropy=8) if scheme == "ewa"
               else Sampler(max_anisotropy=8, anisotropy="ellipse"))  # fmt: skip
    a = sample(tex, sampler, uv, dx, dy, precision="float64")
    b = sample(tex, sampler, rot(uv - 0.5) + 0.5, rot(dx), rot(dy), precision="float64")
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_level_does_not_change_with_eccentricity():
    tex = Texture(np.zeros((512, 512), np.float32))
    ecc = np.array([1, 1.5, 2, 3, 4, 6, 8, 12, 16, 24, 32], float)
    ang = np.linspace(0, 1.3, len(ecc))
    minor = 3.3 / 512
    e1 = np.stack([np.cos(ang), np.sin(ang)], -1)
    e2 = np.stack([-np.sin(ang), np.cos(ang)], -1)
    dx, dy = ecc[:, None] * minor * e1, minor * e2
    _, st = sample(tex, Sampler(min_filter="ewa", max_anisotropy=32, ewa_max_texels=1 << 20),
                   np.full((len(ecc), 2), 0.37), dx, dy, stats=True)  # fmt: skip
    np.testing.assert_allclose(st.lod, np.log2(3.3), rtol=1e-5)
    assert (st.coarser == 0).all()
    assert np.all(np.diff(st.texels) > 0)  # the work grows with the major axis, the level does not


def test_texel_bound_pushes_to_coarser_levels_and_is_counted():
    rng = np.random.default_rng(6)
    tex = Texture(rng.random((256, 256)).astype(np.float32))
    n = 200
    uv = rng.uniform(0, 1, (n, 2))
    ang = rng.uniform(0, np.pi, n)
    dx = np.stack([np.cos(ang), np.sin(ang)], -1) * 60 / 256
    dy = np.stack([-np.sin(ang), np.cos(ang)], -1) * 2.3 / 256  # λ = log2(2.3): away from integers
    free, st_free = sample(tex, Sampler(min_filter="ewa", max_anisotropy=32, ewa_max_texels=1 << 20), uv, dx, dy,
                           stats=True)  # fmt: skip
    bound = 64
    got, st = sample(tex, Sampler(min_filter="ewa", max_anisotropy=32, ewa_max_texels=bound), uv, dx, dy, stats=True)
    assert (st_free.coarser == 0).all() and (st.coarser > 0).all()
    assert np.all(st.texels <= st.levels * bound)
    assert np.all(st.lod >= st_free.lod + st.coarser - 1e-6)
    want, lods, texels, coarser = ewa_model(_levels(tex), uv, dx, dy, 32, 0.0, "repeat", bound)
    np.testing.assert_array_equal(st.coarser, coarser)
    np.testing.assert_allclose(got, want, atol=1e-5)


def test_huge_footprint_stays_bounded():
    tex = Texture(np.random.default_rng(1).random((16, 16)).astype(np.float32))
    dx = np.array([[1e6, 3.0]])
    dy = np.array([[-2.0, 1e5]])
    got, st = sample(tex, Sampler(min_filter="ewa", max_anisotropy=16, ewa_max_texels=256), np.array([[0.5, 0.5]]),
                     dx, dy, stats=True)  # fmt: skip
    assert np.isfinite(got).all() and st.texels[0] <= 256


def test_bad_bound_is_rejected():
    with pytest.raises(ValueError, match="ewa_max_texels"):
        Sampler(min_filter="ewa", ewa_max_texels=0)
