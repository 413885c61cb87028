"""The fused scene truth: agreement with the independent integrate() truth, adaptivity, the cache."""

import dataclasses

import numpy as np
import pytest

from sampling import Texture
from sampling.report import truth_cache
from sampling.report.truth import TruthSettings, integrated_truth, scene_truths
from sampling.scene import load_scene, render

SMALL = TruthSettings(max_strata=32)


def _base(scene, size, device="cpu"):
    return render(scene, filter="bilinear", size=size, device=device)


@pytest.mark.parametrize("scene", ["default", "plane", "spheres"])
def test_fused_truth_agrees_with_the_integrated_truth_within_their_standard_errors(scene):
    # The integrated truth is independent code: NumPy strata and replicates over the renderer's own
    # shaders (sample / sample_cube with a LINEAR level-0 filter) on rays cast through sub-pixel points.
    base = _base(scene, (20, 14))
    box, gauss = scene_truths(base, SMALL, cache=False)
    for fused, pixel_filter, strata in ((box, "box", 32), (gauss, "gaussian", 32)):
        ref = integrated_truth(base, pixel_filter=pixel_filter, max_strata=strata, replicates=6, seed=3)
        # Standard errors are of display-range samples; a pixel whose mean leaves the display range
        # (the sky's HDR sun) has the error of its unclamped samples instead, so it is left out.
        ldr = (fused.reference.image.max(axis=-1) <= 1.0) & (ref.reference.image.max(axis=-1) <= 1.0)
        hdr_a = np.clip(fused.reference.image[~ldr], 0, 1)
        hdr_b = np.clip(ref.reference.image[~ldr], 0, 1)
        # the sun is a few pixels: which truth's samples hit it is chance
        assert np.count_nonzero(np.abs(hdr_a - hdr_b).max(axis=-1) > 0.01) <= 2, pixel_filter
        se = np.hypot(fused.reference.stderr, ref.reference.stderr)[ldr][:, None]
        a, b = fused.reference.image[ldr], ref.reference.image[ldr]
        z = np.abs(a - b) / np.maximum(se, 1e-6)  # the integrated truth shades in float32
        # 6 replicates: the integrated stderr is a t-statistic with 5 degrees of freedom, so a few
        # pixels land far out; the bulk must agree, and no pixel by more than a display step beyond 6 se.
        assert np.mean(z > 4) < 0.03, (pixel_filter, np.sort(z.ravel())[-10:])
        assert np.mean(np.minimum(z, 10) ** 2) < 3.0, pixel_filter
        assert np.all(np.abs(a - b) <= 6 * se + 1 / 255), pixel_filter


def test_every_output_is_written_and_finite():
    box, gauss = scene_truths(_base("default", (24, 16)), SMALL, cache=False)
    for t in (box, gauss):
        assert np.isfinite(t.reference.image).all()
        assert np.isfinite(t.reference.stderr).all()
        assert (t.samples_map > 0).all()
    assert box.samples >= box.samples_map.sum()  # the ring around the image is sampled too
    assert box.samples_cap >= box.samples


def test_a_flat_scene_converges_at_the_first_round_with_zero_error():
    scene = load_scene({
        "camera": {"position": [0, 0, 0], "look_at": [0, 0, -1], "resolution": [16, 12]},
        "materials": {"m": {"kind": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
        "primitives": [],
        "background": {"kind": "color", "color": [0.25, 0.5, 0.75]},
    })  # fmt: skip
    box, gauss = scene_truths(_base(scene, None), SMALL, cache=False)
    for t in (box, gauss):
        np.testing.assert_allclose(t.reference.image, np.broadcast_to([0.25, 0.5, 0.75], (12, 16, 3)), rtol=1e-12)
        assert t.reference.stderr.max() <= 1e-9  # the Gaussian expansion cancels to rounding
        assert t.early_share == 1.0
    assert (box.samples_map == SMALL.min_strata**2).all()


def test_pixels_stop_at_the_target_or_the_cap():
    settings = TruthSettings(max_strata=24, stderr_target=2e-3)
    box, gauss = scene_truths(_base("default", (32, 20)), settings, cache=False)
    for t in (box, gauss):
        ref = t.reference
        assert np.all(ref.stderr[ref.converged] <= settings.stderr_target)
        assert t.capped == int((~ref.converged).sum())
        assert 0.0 < t.early_share <= 1.0
    # a pixel that missed its box target refined to the cap
    assert np.all(box.reference.samples[~box.reference.converged] == 24)
    # the horizon cannot converge at this cap, the flat sky can
    assert 0 < box.capped < box.reference.stderr.size


def test_the_truth_is_cached_by_content(tmp_path, monkeypatch):
    monkeypatch.setenv("TEXSIM_CACHE_DIR", str(tmp_path))
    base = _base("plane", (16, 10))
    first = scene_truths(base, SMALL)
    assert not first[0].cached
    again = scene_truths(base, SMALL)
    assert again[0].cached and again[1].cached
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a.reference.image, b.reference.image)
        np.testing.assert_array_equal(a.reference.stderr, b.reference.stderr)
        np.testing.assert_array_equal(a.samples_map, b.samples_map)
        assert a.samples == b.samples and a.seconds == b.seconds
    key = truth_cache.truth_key(base.scene, dataclasses.asdict(SMALL))
    # anything that changes the truth changes the key: settings, size, texture contents
    assert truth_cache.truth_key(base.scene, dataclasses.asdict(TruthSettings(max_strata=33))) != key
    assert truth_cache.truth_key(base.scene.with_resolution(16, 11), dataclasses.asdict(SMALL)) != key
    texture = next(m.texture for m in base.scene.materials.values() if hasattr(m, "texture"))
    other = Texture(texture.data * np.float32(0.5))
    assert truth_cache.truth_key(base.scene.with_texture(other), dataclasses.asdict(SMALL)) != key
    # a corrupt entry is a miss, and is replaced
    path = next(tmp_path.glob("truth/*.npz"))
    path.write_bytes(b"not a zip")
    assert not scene_truths(base, SMALL)[0].cached
    assert scene_truths(base, SMALL)[0].cached


def test_no_truth_cache_recomputes(tmp_path, monkeypatch):
    monkeypatch.setenv("TEXSIM_CACHE_DIR", str(tmp_path))
    base = _base("plane", (8, 6))
    scene_truths(base, SMALL, cache=False)
    assert not list(tmp_path.glob("truth/*"))


def test_a_scene_without_an_environment_builds_no_cube_map():
    from sampling.report.truth_scene import fused_inputs

    base = _base("plane", (8, 6))
    packed = fused_inputs(base.scene, "cpu")
    assert all(spec[0] in ("texture", "constant") for spec in packed.materials)
    assert packed.background[0] == "constant"


@pytest.mark.parametrize("value", [{"min_strata": 2}, {"max_strata": 3}, {"stderr_target": 0.0},
                                   {"stderr_target": float("nan")}, {"samples_per_texel": -1.0}])  # fmt: skip
def test_bad_settings_name_the_field(value):
    name = next(iter(value))
    with pytest.raises(ValueError, match=name):
        TruthSettings(**value)


def test_fused_truth_runs_on_every_device(device):
    box, gauss = scene_truths(_base("default", (12, 8), device), SMALL, device=device, cache=False)
    assert np.isfinite(box.reference.image).all() and np.isfinite(gauss.reference.image).all()


def test_a_custom_shader_is_integrated_through_the_renderer(monkeypatch):
    from sampling.report.truth_scene import fused_inputs
    from sampling.scene import MATERIAL_SHADERS, ShadeResult

    def flat_red(request):
        return ShadeResult(np.tile(np.float32([1, 0, 0]), (request.pixels.size, 1)))

    monkeypatch.setitem(MATERIAL_SHADERS, "mirror", flat_red)
    base = _base("spheres", (24, 16))
    assert fused_inputs(base.scene, "cpu") is None  # the fused kernel does not model this shader
    box, gauss = scene_truths(base, TruthSettings(max_strata=16), cache=False)
    chrome = base.rays.material_id == base.scene.material_names.index("chrome")
    assert chrome.sum() > 4
    # the sphere's inside is the custom shader's red, whatever the silhouette pixels blend
    np.testing.assert_allclose(np.median(box.reference.image[chrome], axis=0), [1, 0, 0], atol=1e-6)


def test_the_truth_benchmark_script_runs_and_reports_its_rate():
    """bench/truth_time.py (docs/performance.md's truth figures) on a tiny image: it prints a rate per run."""
    import pathlib
    import re
    import subprocess
    import sys

    root = pathlib.Path(__file__).resolve().parents[1]
    proc = subprocess.run([sys.executable, "bench/truth_time.py", "--size", "16x10", "--repeats", "1"], cwd=root,
                          capture_output=True, text=True, timeout=300, check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    rate = re.search(r"M sub-samples\s+([0-9.]+) M/s", proc.stdout)
    assert rate is not None and float(rate.group(1)) > 0, proc.stdout
