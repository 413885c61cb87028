"""Stochastic EWA stays unbiased where EWA's texel bound clips the ellipse's box (2D and cube maps).

EWA sums only the texels of the clipped box (``ewa_max_texels`` at the last level); the stochastic
draw must draw within that box, with EWA's weights. Each case's mean over seeds is compared with
deterministic EWA within its standard error.
"""

import numpy as np
import pytest

from sampling import CubeMap, Sampler, Texture, sample, sample_cube

SEEDS, SPP = 32, 64


def _seed_means(run) -> np.ndarray:
    return np.stack([run(seed) for seed in range(SEEDS)])


def _assert_unbiased(runs: np.ndarray, exact: np.ndarray) -> None:
    mean = runs.mean(axis=0)
    se = runs.std(axis=0, ddof=1) / np.sqrt(SEEDS)
    off = np.abs(mean - exact)
    bad = off > 4.5 * se + 2e-3
    assert not bad.any(), f"stochastic EWA off by up to {off.max():.3f} (se {se.max():.4f}) from EWA"


@pytest.mark.parametrize("case", ["huge", "bound16"])
def test_stochastic_ewa_is_unbiased_when_the_box_is_clipped_2d(case):
    rng = np.random.default_rng(24)
    tex = Texture(rng.random((16, 16, 3)))
    n = 12
    uv = rng.random((n, 2)) * 1.4 - 0.2
    angle = rng.random(n) * np.pi
    major = 1e4 if case == "huge" else 0.6  # 0.6: 9.6 texels at level 0, clipped to 4x4 on the 1x1 level
    dx = np.stack([np.cos(angle), np.sin(angle)], -1) * major
    dy = np.stack([-np.sin(angle), np.cos(angle)], -1) * major * (1.0 if case == "huge" else 0.5)
    fields = dict(wrap_u="clamp_to_border", wrap_v="clamp_to_border", border_color=(1.0, 0.0, 0.0, 1.0),
                  max_anisotropy=8.0, ewa_max_texels=4096 if case == "huge" else 16)
    exact = sample(tex, Sampler(min_filter="ewa", **fields), uv, dx, dy, precision="float64")
    s = Sampler(stochastic="ewa", **fields)
    runs = _seed_means(lambda seed: sample(tex, s, uv, dx, dy, seed=seed, spp=SPP, precision="float64"))
    _assert_unbiased(runs, exact)


def test_stochastic_ewa_is_unbiased_when_the_box_is_clipped_on_a_cube_map():
    rng = np.random.default_rng(25)
    cube = CubeMap(rng.random((6, 4, 4, 3)))
    n = 12
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    ddx = np.cross(d, rng.normal(size=(n, 3)))
    ddx *= 1e3 / np.linalg.norm(ddx, axis=1, keepdims=True)
    ddy = np.cross(d, ddx)
    ddy *= 1e3 / np.linalg.norm(ddy, axis=1, keepdims=True)
    exact = sample_cube(cube, Sampler(min_filter="ewa", max_anisotropy=8.0), d, ddx, ddy, precision="float64")
    s = Sampler(stochastic="ewa", max_anisotropy=8.0)
    runs = _seed_means(lambda seed: sample_cube(cube, s, d, ddx, ddy, seed=seed, spp=SPP, precision="float64"))
    _assert_unbiased(runs, exact)
