"""Float32 against float64 where float32 rounding used to decide something: probe positions at large
uv, and probe counts at axis ratios just above an integer. The bound: |f32 − f64| <= 1e-5 (texels in
[0, 1)) for every filter up to |uv| = 1e3, as the GL filters give."""

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sampling
from sampling import Sampler, Texture

SETTINGS = settings(max_examples=30, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
FILTERS = {
    "trilinear": Sampler(),
    "gl": Sampler(max_anisotropy=16.0),
    "vulkan": Sampler(max_anisotropy=16.0, anisotropy="vulkan"),
    "ellipse": Sampler(max_anisotropy=16.0, anisotropy="ellipse"),
    "ewa": Sampler(min_filter="ewa", max_anisotropy=16.0),
    "sat": Sampler(min_filter="sat"),
}
WRAPS = ["repeat", "mirrored_repeat", "clamp_to_edge", "clamp_to_border", "mirror_clamp_to_edge"]
TEX = Texture(np.random.default_rng(0).random((64, 64, 3)).astype(np.float32))
BOUND = 1e-5


def _lookups(rng, n: int, magnitude: float):
    """uv at |uv| ∈ magnitude·[1, 2) (both signs), footprints of 1/4 to 16 texels, eccentricity >= 8."""
    uv = (rng.choice([-1.0, 1.0], (n, 2)) * magnitude * rng.uniform(1, 2, (n, 2))).astype(np.float32)
    ang = rng.uniform(0, 2 * np.pi, n)
    length = 2.0 ** rng.uniform(-2, 4, (n, 1)) / 64
    rot = np.stack([np.cos(ang), np.sin(ang)], -1)
    dx = (rot * length).astype(np.float32)
    dy = (np.stack([-rot[:, 1], rot[:, 0]], -1) * length * rng.uniform(0, 1, (n, 1)) / 8).astype(np.float32)
    return uv, dx, dy


def _max_error(sampler: Sampler, uv, dx, dy) -> float:
    # with stats, as the probe-count tests below: their kernels are these (compiled once for both)
    c32, _ = sampling.sample(TEX, sampler, uv, dx, dy, stats=True)
    c64, _ = sampling.sample(TEX, sampler, uv, dx, dy, stats=True, precision="float64")
    return float(np.abs(c32.astype(np.float64) - c64).max())


# Every filter under both periodic wraps, whose texel coordinates at large |uv| come from a reduction
# that float32 can get wrong; each clamping wrap under two filters (with |uv| >= 1, as _lookups draws
# them, a clamping wrap puts every tap on the edge whatever the rounding: more filters under it would
# tell nothing apart).
WRAP_CASES = [(name, wrap) for name in FILTERS for wrap in WRAPS[:2]] + [
    (name, wrap) for k, wrap in enumerate(WRAPS[2:]) for name in list(FILTERS)[2 * k : 2 * k + 2]
]


@pytest.mark.parametrize(("name", "wrap"), WRAP_CASES)
@pytest.mark.parametrize("magnitude", [1.0, 1e2, 1e3])
def test_float32_within_1e5_of_float64_up_to_uv_1e3(name, wrap, magnitude):
    """The probes at uv + t·d were rounded at |uv|: 1.9e-3 at |uv| = 1e3 for the three schemes (repeat)."""
    rng = np.random.default_rng([len(name), WRAPS.index(wrap), int(magnitude)])
    sampler = dataclasses.replace(FILTERS[name], wrap_u=wrap, wrap_v=wrap, border_color=(0.2, 0.4, 0.6, 1.0))
    assert _max_error(sampler, *_lookups(rng, 400, magnitude)) <= BOUND


@SETTINGS
@given(case=st.sampled_from(WRAP_CASES), log_mag=st.floats(-1, 3), seed=st.integers(0, 2**32 - 1))
def test_float32_tracks_float64_for_any_uv_up_to_1e3(case, log_mag, seed):
    """Property: any filter, wrap (the kernels of WRAP_CASES) and |uv| <= 2e3: |f32 − f64| <= 1e-5."""
    name, wrap = case
    rng = np.random.default_rng(seed)
    sampler = dataclasses.replace(FILTERS[name], wrap_u=wrap, wrap_v=wrap)
    assert _max_error(sampler, *_lookups(rng, 16, 10.0**log_mag)) <= BOUND


# ---- the ellipse scheme's probe count at ratios just above an integer -----------------------------


def _ratio_footprints(ratios: np.ndarray, rng, conjugate: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """dx, dy (float32) whose ellipse has major/minor = ratio: rotated, non-orthogonal derivatives
    (``conjugate``), or the axes themselves (|dx| / |dy| = ratio, what GL and Vulkan compare)."""
    n = len(ratios)
    ang = rng.uniform(0, 2 * np.pi, n)
    minor = 2.0 ** rng.uniform(-1, 1, n) / 64
    major = minor * ratios
    rot = np.stack([np.cos(ang), np.sin(ang)], -1)
    perp = np.stack([-rot[:, 1], rot[:, 0]], -1)
    # dx, dy = J·(cos, sin), J·(−sin, cos): any pair of conjugate radii of the same ellipse
    mix = rng.uniform(0, 2 * np.pi, (n, 1)) if conjugate else np.zeros((n, 1))
    a, b = rot * major[:, None], perp * minor[:, None]
    dx = a * np.cos(mix) + b * np.sin(mix)
    dy = -a * np.sin(mix) + b * np.cos(mix)
    return dx.astype(np.float32), dy.astype(np.float32)


@pytest.mark.parametrize("eps", [1e-7, 1e-6, 3e-6, 1e-5])
def test_ellipse_probe_counts_agree_just_above_integer_ratios(eps):
    """The float32 eigen-decomposition (slack 1e-5) and float64's (1e-12) disagreed on N: up to 7.8e-3."""
    rng = np.random.default_rng(int(eps * 1e7))
    ratios = np.repeat(np.arange(2.0, 16.0), 20) * (1 + eps)
    dx, dy = _ratio_footprints(ratios, rng)
    uv = rng.random((len(ratios), 2)).astype(np.float32)
    s = FILTERS["ellipse"]
    c32, st32 = sampling.sample(TEX, s, uv, dx, dy, stats=True)
    c64, st64 = sampling.sample(TEX, s, uv, dx, dy, stats=True, precision="float64")
    np.testing.assert_array_equal(st32.probes, st64.probes)
    assert float(np.abs(c32 - c64).max()) <= BOUND


@SETTINGS
@given(scheme=st.sampled_from(["gl", "vulkan", "ellipse"]), k=st.integers(1, 16), log_eps=st.floats(-9, -3),
       seed=st.integers(0, 2**32 - 1))  # fmt: skip
def test_probe_count_is_the_same_in_both_precisions(scheme, k, log_eps, seed):
    """Property: whatever the ratio, float32 and float64 take the same number of probes (every scheme)."""
    rng = np.random.default_rng(seed)
    ratios = np.full(8, k * (1 + rng.choice([-1, 1], 8) * 10.0**log_eps))
    dx, dy = _ratio_footprints(np.maximum(ratios, 1.0), rng, conjugate=scheme == "ellipse")
    uv = rng.random((8, 2)).astype(np.float32)
    _, st32 = sampling.sample(TEX, FILTERS[scheme], uv, dx, dy, stats=True)
    _, st64 = sampling.sample(TEX, FILTERS[scheme], uv, dx, dy, stats=True, precision="float64")
    np.testing.assert_array_equal(st32.probes, st64.probes)


# ---- profiles: the drivers' own coordinate arithmetic ---------------------------------------------


def test_softpipe_forms_repeat_coordinates_in_float32():
    """softpipe computes s·size − 1/2 in float32 on the unreduced s: at |uv| = 300 on a 37-wide level
    its bilinear weights move by 4e-4 from the exact ones (Mesa cross-check: tests/test_gl_crosscheck.py)."""
    import gl_harness as gh
    import mesa_model

    rng = np.random.default_rng(3)
    levels = [rng.random((23, 37, 4), dtype=np.float32)]
    uv, dx, dy = gh.affine_mapping(16, (-300.7, 211.3), (1 / 256, 1 / 1024), (-1 / 1024, 1 / 256)).coordinates()
    tex = Texture(levels[0])
    for prof, want_close in (("softpipe", True), ("llvmpipe", False)):
        got = sampling.sample(tex, Sampler(profile=prof), *(a.astype(np.float32) for a in (uv, dx, dy)))
        model = mesa_model.sample(levels, uv, dx, dy, driver="softpipe")
        err = float(np.abs(got - model).max())
        assert (err <= 1e-6) if want_close else (err > 1e-5), (prof, err)
    with pytest.raises(ValueError, match="^coords: unknown value"):
        sampling.profile("softpipe", coords="float16")
