"""Report building blocks on synthetic data: crop choice, colour scales, the scene in words (no rendering)."""

import numpy as np
import pytest

from sampling.report.crops import choose_crops, crop_side, window_sums
from sampling.report.images import Scale, false_colour, outline, zoom


def test_window_sums_match_a_direct_sum():
    rng = np.random.default_rng(0)
    v = rng.random((20, 30))
    s = window_sums(v, 8)
    assert s.shape == (13, 23)
    for y, x in [(0, 0), (5, 7), (12, 22)]:
        np.testing.assert_allclose(s[y, x], v[y : y + 8, x : x + 8].sum(), rtol=1e-12)


def test_crops_find_where_the_filters_disagree_without_overlapping():
    rng = np.random.default_rng(1)
    h, w = 96, 160
    base = np.full((h, w, 3), 0.5)
    imgs = [base + 0.001 * rng.standard_normal(base.shape) for _ in range(4)]
    imgs[2][40:56, 100:116] += 0.4  # one filter differs here
    imgs[3][10:26, 10:26] -= 0.2  # another, less, here
    crops = choose_crops(imgs, count=3)
    side = crop_side(w, h)
    assert side == 16 and len(crops) == 3
    first, second = crops[0], crops[1]
    assert (first.x0, first.y0) == (100, 40) and (second.x0, second.y0) == (10, 10)
    for a in crops:
        assert a.x1 - a.x0 == side and 0 <= a.x0 and a.x1 <= w and 0 <= a.y0 and a.y1 <= h
        for b in crops:
            if a is not b:
                assert a.x1 <= b.x0 or b.x1 <= a.x0 or a.y1 <= b.y0 or b.y1 <= a.y0, (a, b)
    assert first.rect_text == "x 100–115, y 40–55 (16x16 px)"


def test_the_zone_plate_crop_lies_on_the_zone_plate_material():
    rng = np.random.default_rng(2)
    h, w = 64, 96
    mat = np.full((h, w), -1)
    mat[32:, :48] = 0
    mat[32:, 48:] = 1  # the zone plate, right half of the ground
    imgs = [rng.random((h, w, 3)) * (1 + k) for k in range(3)]
    crops = choose_crops(imgs, mat, zone_material_id=1, count=2)
    z = crops[0]
    assert z.label == "zone plate"
    assert (mat[z.y0 : z.y1, z.x0 : z.x1] == 1).mean() >= 0.75
    assert [c.label[:24] for c in crops[1:]] == ["filters disagree most (1", "filters disagree most (2"]
    names = ["checker", "zoneplate"]
    labelled = choose_crops(imgs, mat, zone_material_id=1, count=1, material_names=names)
    assert labelled[1].label.startswith("filters disagree most (1, on ") and labelled[1].label.endswith(")")


def test_log_scale_colours_and_ticks():
    s = Scale("inferno", 1e-4, 1.0, log=True)
    t = s.normalise(np.array([1e-6, 1e-4, 1e-2, 1.0, 10.0, np.nan]))
    np.testing.assert_allclose(t, [0, 0, 0.5, 1, 1, 0])
    assert [label for _, label in s.ticks()] == ["1e-4", "1e-3", "1e-2", "1e-1", "1"]
    assert s.ticks()[0][0] == 0 and s.ticks()[-1][0] == 1
    rgb = false_colour(np.array([[1e-4, 1.0]]), s, mask=np.array([[True, False]]))
    assert rgb.shape == (1, 2, 3) and rgb.dtype == np.uint8 and (rgb[0, 1] == 64).all()
    assert len(s.gradient_stops()) == 17 and all(c.startswith("#") and len(c) == 7 for c in s.gradient_stops())


@pytest.mark.parametrize("vmin,vmax,labels", [(-0.02, 0.02, ["-0.02", "-0.01", "0", "0.01", "0.02"]),
                                              (0.0, 3.0, ["0", "1", "2", "3"]),
                                              (-3.25, 21.0, ["0", "5", "10", "15", "20"])])  # fmt: skip
def test_linear_scales_tick_at_round_values_inside_the_bar(vmin, vmax, labels):
    s = Scale("RdBu_r", vmin, vmax)
    np.testing.assert_allclose(s.normalise(np.array([vmin, (vmin + vmax) / 2, vmax])), [0, 0.5, 1])
    ticks = s.ticks()
    assert [label for _, label in ticks] == labels
    for t, label in ticks:
        assert 0 <= t <= 1 and abs(vmin + t * (vmax - vmin) - float(label)) < 1e-9


def test_zoom_and_outline_keep_pixels_square():
    img = np.arange(4 * 6 * 3, dtype=np.uint8).reshape(4, 6, 3)
    z = zoom(img, (1, 1, 4, 3), 3)
    assert z.shape == (6, 9, 3) and (z[:3, :3] == img[1, 1]).all()
    o = outline(img, [(1, 1, 3, 3)])
    assert (o[0, 0:4] == (255, 64, 255)).all() and (o[1:3, 1:3] == img[1:3, 1:3]).all()


def test_the_scene_in_words_names_every_surface_and_the_zone_plate():
    from sampling.report.describe import describe_scene, zone_plate_material
    from sampling.scene.render import resolve_scene

    scene = resolve_scene("default")
    d = describe_scene(scene)
    assert zone_plate_material(scene) == "zoneplate"
    assert [p["kind"] for p in d["primitives"]] == ["quad", "quad", "sphere", "sphere"]
    assert "radius 1" in d["primitives"][2]["geometry"]
    assert "fov" not in d["camera"] and "55°" in d["camera"] and "640x480" in d["camera"]
    assert "procedural sky" in d["environment"] and "2 quads" in d["summary"] and "2 spheres" in d["summary"]
    kinds = {m["name"]: m["kind"] for m in d["materials"]}
    assert kinds == {"checker": "textured", "zoneplate": "textured", "chrome": "mirror", "clay": "diffuse"}
