"""Footprint filters (issue 3) at their edges: huge and degenerate footprints, float32 against float64."""

import numpy as np
import pytest

import sampling
from sampling import Sampler, Texture


def footprints(rng, n, magnitude):
    ang = rng.uniform(0, 2 * np.pi, n)
    rot = np.stack([np.cos(ang), np.sin(ang)], -1)
    dx = (rot * magnitude).astype(np.float32)
    dy = (np.stack([-rot[:, 1], rot[:, 0]], -1) * magnitude * rng.uniform(0, 1, (n, 1))).astype(np.float32)
    return dx, dy


@pytest.mark.parametrize("magnitude", [1e2, 1e4, 1e6, 1e8, 1e10, 1e20, 1e30])
def test_ewa_stays_finite_for_huge_footprints(magnitude):
    """AC − B²/4 cancelled to <= 0 in float32 (|d| >= 1e8 here: NaN colours); and squares of 1e19+ overflowed."""
    rng = np.random.default_rng(int(np.log10(magnitude)))
    data = rng.random((64, 64, 2)).astype(np.float32)
    tex = Texture(data)
    n = 300
    dx, dy = footprints(rng, n, magnitude)
    uv = rng.random((n, 2)).astype(np.float32)
    s = Sampler(min_filter="ewa", max_anisotropy=16.0)
    c32, st = sampling.sample(tex, s, uv, dx, dy, stats=True)
    c64 = sampling.sample(tex, s, uv, dx, dy, precision="float64")
    assert np.isfinite(c32).all() and (st.texels > 0).all()
    assert (st.texels <= s.ewa_max_texels).all()
    assert c32.min() >= data.min() - 1e-6 and c32.max() <= data.max() + 1e-6
    # the clipped box at the last level sums up to 4096 weights: (K − 1)·u relative, docs/stability.md
    np.testing.assert_allclose(c32, c64, rtol=0, atol=4096 * 2.0**-24)
