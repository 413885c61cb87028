import numpy as np
import pytest

from sampling import Sampler, Texture, sample
from sampling.filtering import build_sat
from sampling.reference import wrap_index

WRAPS = ["repeat", "clamp_to_edge", "mirrored_repeat", "clamp_to_border", "mirror_clamp_to_edge"]
BORDER = (0.25, 0.5, 0.75, 1.0)


def _box_mean(data, x0, x1, y0, y1, wrap_u, wrap_v, border=BORDER):
    """Exact mean of the box-reconstructed texture over [x0, x1] x [y0, y1] (texel units)."""
    h, w, c = data.shape

    def weights(a0, a1, n, mode):
        ks = np.arange(int(np.floor(a0)), int(np.ceil(a1)))
        cover = np.clip(np.minimum(ks + 1, a1) - np.maximum(ks, a0), 0, None)
        idx, inside = wrap_index(ks, n, mode)
        return cover, idx, np.ones(len(ks), bool) if inside is None else inside

    cu, iu, mu = weights(x0, x1, w, wrap_u)
    cv, iv, mv = weights(y0, y1, h, wrap_v)
    texels = data[np.ix_(iv, iu)]
    inside = mv[:, None] & mu[None, :]
    texels = np.where(inside[..., None], texels, np.asarray(border[:c]))
    return np.einsum("j,i,jic->c", cv, cu, texels) / ((x1 - x0) * (y1 - y0))


@pytest.mark.parametrize("wrap_u", WRAPS)
@pytest.mark.parametrize("wrap_v", ["repeat", "clamp_to_border", "mirror_clamp_to_edge"])
def test_sat_matches_exact_box_mean(wrap_u, wrap_v, device):
    rng = np.random.default_rng(WRAPS.index(wrap_u) * 10 + WRAPS.index(wrap_v))
    data = rng.random((23, 37, 3)).astype(np.float32)
    tex = Texture(data)
    n = 300
    uv = rng.uniform(-2.5, 2.5, (n, 2))
    gx = rng.normal(size=(n, 2)) * 10.0 ** rng.uniform(-3, 0.3, (n, 1))
    gy = rng.normal(size=(n, 2)) * 10.0 ** rng.uniform(-3, 0.3, (n, 1))
    sampler = Sampler(min_filter="sat", wrap_u=wrap_u, wrap_v=wrap_v, border_color=BORDER)
    got, st = sample(tex, sampler, uv, gx, gy, stats=True, precision="float64", device=device)
    assert not np.isnan(got).any()
    W, H = 37, 23
    for k in range(n):
        hu = max(0.5 * (abs(gx[k, 0]) + abs(gy[k, 0])) * W, 0.5)
        hv = max(0.5 * (abs(gx[k, 1]) + abs(gy[k, 1])) * H, 0.5)
        cx, cy = uv[k, 0] * W, uv[k, 1] * H
        want = _box_mean(data.astype(float), cx - hu, cx + hu, cy - hv, cy + hv, wrap_u, wrap_v)
        np.testing.assert_allclose(got[k], want, rtol=1e-9, atol=1e-9, err_msg=f"lookup {k}")
    assert (st.probes == 1).all() and (st.levels == 1).all() and (st.texels > 0).all()


def test_sat_magnified_is_bilinear_in_the_interior():
    rng = np.random.default_rng(7)
    data = rng.random((16, 16, 1)).astype(np.float32)
    tex = Texture(data)
    uv = rng.uniform(0.1, 0.9, (200, 2))
    tiny = np.full((200, 2), 1e-4)
    sat = sample(tex, Sampler(min_filter="sat"), uv, tiny, tiny * [1, -1], precision="float64")
    bil = sample(tex, Sampler(min_filter="linear", mag_filter="linear"), uv, precision="float64")
    np.testing.assert_allclose(sat, bil, atol=2e-3)  # the 1e-4 footprint widens the tent slightly


def test_float64_table_is_needed_on_large_textures():
    """A float32 SAT of a 2048^2 texture loses the small boxes far from the origin; float64 keeps them."""
    rng = np.random.default_rng(3)
    data = rng.random((2048, 2048, 1)).astype(np.float32)
    x0, y0 = 2000, 2010
    exact = data[y0 : y0 + 2, x0 : x0 + 3, 0].astype(np.float64).mean()
    sat64 = build_sat(data)[..., 0]
    sat32 = np.zeros_like(sat64, dtype=np.float32)
    sat32[1:, 1:] = data[..., 0].cumsum(axis=0, dtype=np.float32).cumsum(axis=1, dtype=np.float32)

    def box(s):
        return (s[y0 + 2, x0 + 3] - s[y0, x0 + 3] - s[y0 + 2, x0] + s[y0, x0]) / 6.0

    assert abs(box(sat64) - exact) < 1e-9
    assert abs(float(box(sat32)) - exact) > 1e-2
    tex = Texture(data)
    uv = np.array([[(x0 + 1.5) / 2048, (y0 + 1.0) / 2048]])
    got = sample(tex, Sampler(min_filter="sat"), uv, np.array([[3 / 2048, 0]]), np.array([[0, 2 / 2048]]))
    assert abs(float(got[0, 0]) - exact) < 1e-6


def test_sat_needs_derivatives():
    tex = Texture(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="duv_dx"):
        sample(tex, Sampler(min_filter="sat"), np.zeros((1, 2)))
