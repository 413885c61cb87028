"""The fused ground truth against a float64 NumPy supersampler that shares no texsim code
(tests/independent_truth.py): a textured quad at a grazing angle and a mirror sphere under the sky."""

import imageio.v3 as iio
import independent_truth as it
import numpy as np
import pytest

from sampling.report.truth import TruthSettings, scene_truths
from sampling.scene import load_scene, render

# The embedded sky's numbers (sampling/environment/sky.py DEFAULT_SKY), rasterised at 64² x 4² per face.
SKY = {"sun_direction": (0.5, 0.6, -0.62), "sun_radiance": (1000.0, 900.0, 750.0), "sun_angular_radius": 0.03,
       "glow": (3.0, 2.4, 1.6), "glow_width": 0.12, "zenith": (0.25, 0.45, 1.0), "horizon": (1.1, 1.1, 1.05),
       "ground": (0.18, 0.15, 0.12)}  # fmt: skip
SIZE = (20, 12)


def scene_dict() -> dict:
    return {
        "name": "grazing",
        "camera": {"position": [0, 0.4, 0], "look_at": [0, 0.25, -4], "up": [0, 1, 0], "fov_y": 50,
                   "resolution": list(SIZE)},
        "textures": {"noise": {"path": "noise.png", "color_space": "linear"}},
        "materials": {"floor": {"kind": "textured", "texture": "noise"}, "chrome": {"kind": "mirror",
                                                                                  "tint": [0.9, 0.8, 0.7]}},
        "primitives": [
            {"kind": "quad", "corner": [-20, 0, 1], "edge_u": [40, 0, 0], "edge_v": [0, 0, -60],
             "material": "floor", "uv": {"scale": [20, 30]}},
            {"kind": "sphere", "center": [0.6, 0.5, -3.0], "radius": 0.45, "material": "chrome"},
        ],
        "environment": {"source": "sky"},
        "background": {"kind": "environment"},
    }  # fmt: skip


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    folder = tmp_path_factory.mktemp("grazing")
    rng = np.random.default_rng(21)
    texels = rng.integers(0, 256, (16, 16, 3), dtype=np.uint8)
    iio.imwrite(folder / "noise.png", texels)
    spec = scene_dict()
    scene = load_scene(spec, base_dir=folder)
    return spec, scene, {"noise": texels.astype(np.float64) / 255.0}


def test_independent_sky_cube_is_the_scenes():
    """Its own sky and face layout give texsim's environment texels (the cube is rasterised, not read)."""
    ours = it.rasterise_cube(SKY, 64, 4)
    from sampling.environment.sky import default_environment  # the scene's "sky" source

    theirs = np.asarray(default_environment(64).level(0), np.float64)[..., :3]
    np.testing.assert_allclose(ours, theirs, rtol=1e-6, atol=1e-6)


def test_fused_truth_agrees_with_the_independent_supersampler(setup):
    spec, scene, textures = setup
    base = render(scene, filter="bilinear", size=SIZE)
    box, _ = scene_truths(base, TruthSettings(max_strata=32), cache=False)
    cube = it.rasterise_cube(SKY, 64, 4)
    ours, se_ours = it.supersample(spec, textures, cube, strata=12, replicates=6, seed=4)
    a, b = box.reference.image, ours
    # The fused truth's standard error is of display-range samples, so pixels beyond 1 (the sky near
    # the horizon is 1.1, the sun ~1000) are compared apart: relative to their value, the sun's few
    # pixels aside (which samples hit it is chance).
    ldr = (a.max(axis=-1) <= 1.0) & (b.max(axis=-1) <= 1.0)
    rel = np.abs(a[~ldr] - b[~ldr]).max(axis=-1) / np.maximum(a[~ldr], b[~ldr]).max(axis=-1)
    assert np.count_nonzero(rel > 0.01) <= 3, np.sort(rel)[-6:]
    assert ldr.mean() > 0.5
    se = np.hypot(box.reference.stderr, se_ours)[ldr][:, None]
    z = np.abs(a[ldr] - b[ldr]) / np.maximum(se, 1e-6)
    # 6 replicates: our stderr is a t-statistic with 5 degrees of freedom, so a few pixels land far out.
    assert np.mean(z > 4) < 0.03, np.sort(z.ravel())[-10:]
    assert np.mean(np.minimum(z, 10) ** 2) < 3.0
    assert np.all(np.abs(a[ldr] - b[ldr]) <= 6 * se + 1 / 255)
    # the scene shows what it is meant to: floor, sphere and sky all in view, the floor at a grazing angle
    assert np.ptp(a[ldr]) > 0.3
