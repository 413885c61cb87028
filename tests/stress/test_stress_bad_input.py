"""Bad input at every public boundary: errors that name the argument, or a documented defined result."""

import numpy as np
import pytest

import sampling
from sampling import Sampler, Texture

TEX = Texture(np.random.default_rng(0).random((8, 8, 2)).astype(np.float32))
UV = np.full((3, 2), 0.3)


@pytest.mark.parametrize("arg", ["uv", "duv_dx", "duv_dy", "lod"])
def test_float64_values_beyond_float32_range_are_rejected(arg):
    """1e39 is finite in float64 but inf once cast to float32: it must not sample texel 0 silently."""
    big = np.full((3, 2), 1e39)
    kwargs = {"uv": UV, "duv_dx": None, "duv_dy": None, "lod": None}
    if arg == "lod":
        kwargs["lod"] = np.full(3, 1e39)
    elif arg == "uv":
        kwargs["uv"] = big
    else:
        kwargs["duv_dx"] = kwargs["duv_dy"] = np.zeros((3, 2))
        kwargs[arg] = big
    with pytest.raises(ValueError, match=f"^{arg}: contains [36] non-finite.*float32 range"):
        sampling.sample(TEX, Sampler(), kwargs.pop("uv"), **{k: v for k, v in kwargs.items() if k != "lod"},
                        lod=kwargs["lod"])  # fmt: skip


def test_float64_precision_accepts_what_float64_can_hold():
    got = sampling.sample(TEX, Sampler(min_filter="nearest", mag_filter="nearest"), np.array([[1e39, 0.3]]),
                          precision="float64")  # fmt: skip
    assert np.isfinite(got).all()
