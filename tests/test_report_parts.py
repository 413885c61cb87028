"""Report building blocks on synthetic data: crop choice, colour scales, the scene in words (no rendering)."""

import math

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


def test_the_stored_colour_maps_are_matplotlibs():
    from sampling.report import colormaps

    for name in colormaps.TABLES:
        np.testing.assert_array_equal(colormaps.table(name), colormaps.from_matplotlib(name), err_msg=name)
    assert colormaps.table("plasma").shape == (colormaps.LEVELS, 3)  # not stored: read from matplotlib


def test_a_false_colour_map_is_a_palette_of_its_colour_map_and_grey():
    from sampling.report.colormaps import LEVELS, table
    from sampling.report.images import colour_index

    rng = np.random.default_rng(7)
    values = rng.uniform(-0.5, 1.5, (9, 13))
    values[0, 0], values[0, 1], values[0, 2] = np.nan, np.inf, -np.inf
    mask = rng.random((9, 13)) > 0.2
    p = colour_index(values, Scale("viridis", 0.0, 1.0), mask)
    want = np.rint(np.clip(np.nan_to_num(values, nan=0.0), 0.0, 1.0) * (LEVELS - 1)).astype(int)
    got = p.index.astype(int)
    np.testing.assert_array_equal(got[mask], want[mask])
    assert (got[~mask] == LEVELS).all() and (p.palette[LEVELS] == 64).all()
    np.testing.assert_array_equal(p.rgb()[mask], table("viridis")[want[mask]])


def test_srgb_codes_are_the_direct_encodings_rounded():
    from sampling.report.images import _srgb8_tables, to_srgb8
    from sampling.texture import linear_to_srgb

    next_first, _ = _srgb8_tables()
    steps = next_first[:255].astype(np.int64)  # each code's first float32: the values on either side of it
    near = np.concatenate([steps + d for d in (-2, -1, 0, 1, 2)]).astype(np.uint32).view(np.float32)
    rng = np.random.default_rng(11)
    spread = np.concatenate([near, rng.random(50_000), 10.0 ** rng.uniform(-12, 0, 50_000)]).astype(np.float32)
    direct = np.round(linear_to_srgb(spread) * 255.0).astype(np.uint8)  # float32 throughout, as images are
    np.testing.assert_array_equal(to_srgb8(spread.reshape(-1, 1, 1))[:, 0, 0], direct)
    exact = np.round(linear_to_srgb(spread.astype(np.float64)) * 255.0)  # float64: at most a rounding tie apart
    assert np.abs(direct - exact).max() <= 1
    odd = to_srgb8(np.array([[[np.nan, -1.0, 2.0], [np.inf, -np.inf, 0.5]]]))
    half = int(np.round(linear_to_srgb(np.float32(0.5)) * 255.0))
    assert odd.tolist() == [[[0, 0, 255], [255, 0, half]]]
    assert to_srgb8(np.zeros((2, 3))).shape == (2, 3, 3) and to_srgb8(np.ones((2, 3, 4))).shape == (2, 3, 3)


def test_linear_ticks_are_matplotlibs():
    from matplotlib.ticker import MaxNLocator

    from sampling.report.ticks import linear_ticks

    rng = np.random.default_rng(5)
    for _ in range(300):
        lo = 0.0 if rng.random() < 0.2 else rng.normal() * 10 ** rng.uniform(-4, 4)
        hi = lo + 10 ** rng.uniform(-4, 4)
        span = hi - lo
        want = [v for v in MaxNLocator(5, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
                if lo - 1e-9 * span <= v <= hi + 1e-9 * span]  # fmt: skip
        np.testing.assert_allclose(linear_ticks(lo, hi, 5), want, rtol=1e-9, atol=1e-9 * span, err_msg=(lo, hi))


def test_log_ticks_label_decades_and_enough_digits_between():
    from sampling.report.ticks import log_ticks

    wide = log_ticks(0.5, 2000.0)
    assert [v for v, labelled in wide if labelled] == [1.0, 10.0, 100.0, 1000.0]
    assert [v for v, labelled in log_ticks(0.02, 0.2) if labelled] == [0.02, 0.03, 0.05, 0.1, 0.2]
    narrow = log_ticks(21.0, 38.0)
    assert [v for v, labelled in narrow if labelled] == [30.0] and all(21 <= v <= 38 for v, _ in narrow)


def _rows(n: int, rng) -> list[dict]:
    families = ["gl", "aniso", "ewa", "approx"]
    rows = []
    for k in range(n):
        t = 0.02 * 1.3 ** rng.normal(size=1)[0] if k % 3 else 0.02  # a crowd near 20 ms
        rows.append({"name": f"filter-{k:02d}-{'x' * (k % 9)}", "family": families[k % 4], "time_s": t,
                     "time_s_q1": t * 0.97, "time_s_q3": t * 1.04, "rmse": 0.03 * 1.2 ** rng.normal(),
                     "rmse_gaussian": 0.02, "dram_bytes_per_pixel": 10.0 + k,
                     "derivatives": "exact" if k % 5 else "cone"})  # fmt: skip
    return rows


def test_plot_labels_stay_inside_the_axes_and_overlap_no_other_label():
    from sampling.report.labels import Box, place_labels

    rng = np.random.default_rng(2)
    centres = [(300 + rng.normal() * 25, 200 + rng.normal() * 25) for _ in range(30)]  # one dense cluster
    names = [f"aniso{k}-gl" for k in range(30)]
    area = Box(66, 34, 636, 434)
    placed = place_labels(centres, names, [Box(x - 4, y - 4, x + 4, y + 4) for x, y in centres], area)
    boxes = [p.box for p in placed]
    assert len(boxes) == 30
    for k, a in enumerate(boxes):
        assert area.x0 <= a.x0 and a.x1 <= area.x1 and area.y0 <= a.y0 and a.y1 <= area.y1
        for b in boxes[k + 1 :]:
            assert min(a.x1, b.x1) <= max(a.x0, b.x0) or min(a.y1, b.y1) <= max(a.y0, b.y0), (a, b)
    far = [p for p, (x, y) in zip(placed, centres, strict=True) if math.dist(p.box.nearest(x, y), (x, y)) > 12]
    assert all(p.leader for p in far)  # a label that had to move away is joined to its point


def test_the_time_plot_is_svg_with_every_point_its_spread_label_and_the_front_ringed(tmp_path):
    import xml.etree.ElementTree as ET

    from sampling.report.plots import time_error_plot, traffic_error_plot

    rows = _rows(17, np.random.default_rng(4))
    front = [0, 3, 6]
    svg, w, h = time_error_plot(str(tmp_path / "t.svg"), rows, "rmse", front, "CPU time", "time_s")
    assert (tmp_path / "t.svg").read_text().strip() == svg.strip()
    root = ET.fromstring(svg)
    ns = "{http://www.w3.org/2000/svg}"
    assert root.tag == f"{ns}svg" and (int(root.get("width")), int(root.get("height"))) == (w, h)
    tips = [g.find(f"{ns}title").text for g in root.iter(f"{ns}g") if g.find(f"{ns}title") is not None]
    assert len(tips) == 17 and all(r["name"] in tip for r, tip in zip(rows, tips, strict=True))
    assert sum("Pareto front" in tip for tip in tips) == 3
    texts = {t.text for t in root.iter(f"{ns}text")}
    assert {r["name"] for r in rows} <= texts and "Pareto front" in texts and "aniso, LOD: cone" in texts
    assert sum(1 for p in root.iter(f"{ns}path") if "v5" in p.get("d", "")) == 17  # q1–q3 bars with caps
    svg2, _, _ = traffic_error_plot(str(tmp_path / "m.svg"), rows, "model")
    assert len([g for g in ET.fromstring(svg2).iter(f"{ns}g") if g.find(f"{ns}title") is not None]) == 17


def test_counts_are_coloured_as_the_same_values_as_floats():
    from sampling.report.images import colour_index

    counts = np.random.default_rng(9).integers(0, 400, (31, 17)).astype(np.int32)
    for scale in (Scale("magma", 1.0, 300.0, True), Scale("cividis", 0.0, 64.0)):
        np.testing.assert_array_equal(colour_index(counts, scale).index,
                                      colour_index(counts.astype(np.float64), scale).index)  # fmt: skip


def test_removing_an_old_report_removes_it_all_and_follows_no_link(tmp_path):
    from sampling._outdir import remove_tree

    old, outside = tmp_path / "old", tmp_path / "outside"
    (old / "images").mkdir(parents=True)
    outside.mkdir()
    (outside / "keep.png").write_bytes(b"mine")
    for k in range(40):
        (old / "images" / f"f{k}.png").write_bytes(b"x" * k)
    (old / "index.html").write_text("page")
    (old / "images" / "link").symlink_to(outside)
    (old / "to_file").symlink_to(outside / "keep.png")
    remove_tree(str(old))
    assert not old.exists() and (outside / "keep.png").read_bytes() == b"mine"
    remove_tree(str(tmp_path / "absent"))  # nothing there: nothing to do, no error


def test_box_plots_put_each_box_at_its_rows_quartiles_on_a_linear_or_a_log_axis():
    import xml.etree.ElementTree as ET

    from sampling.report.boxplot import Panel, box_plot_svg

    rng = np.random.default_rng(11)
    linear = [rng.uniform(1.0, 3.0, 9), rng.uniform(2.0, 4.0, 14)]  # spans under 20x: a linear axis
    wide = [rng.uniform(0.01, 0.1, 7), rng.uniform(1.0, 50.0, 12)]  # over 20x: log
    svg, w, h = box_plot_svg(["a", "b"], [Panel("lin", linear), Panel("log", wide, " ms")], ["#123", "#456"], "t")
    ns = "{http://www.w3.org/2000/svg}"
    root = ET.fromstring(svg)
    assert (int(root.get("width")), int(root.get("height"))) == (w, h)
    boxes = [g for g in root.iter(f"{ns}g") if g.find(f"{ns}title") is not None]
    assert len(boxes) == 4 and "log (log)" in {t.text for t in root.iter(f"{ns}text")}
    for g, values, log in zip(boxes, [*linear, *wide], [False, False, True, True], strict=True):  # panel by panel
        q = np.quantile(values, [0.0, 0.25, 0.5, 0.75, 1.0])
        f = np.log10 if log else (lambda v: v)
        rect, median = g.find(f"{ns}rect"), g.find(f"{ns}line")
        x0, x1 = float(rect.get("x")), float(rect.get("x")) + float(rect.get("width"))
        # the median's place between the quartiles, in pixels, is its place in value (or log value)
        np.testing.assert_allclose((float(median.get("x1")) - x0) / (x1 - x0),
                                   (f(q[2]) - f(q[1])) / (f(q[3]) - f(q[1])), atol=0.02)  # fmt: skip
        lo, _, q1, q3, _, hi = (float(v) for v in g.find(f"{ns}path").get("d").replace("M", " ").replace("H", " ")
                                .split()[:6])  # the whiskers: min to q1, q3 to max  # fmt: skip
        assert (q1, q3) == pytest.approx((x0, x1), abs=0.11)
        iqr = f(q[3]) - f(q[1])
        np.testing.assert_allclose([(x0 - lo) / (x1 - x0), (hi - x1) / (x1 - x0)],
                                   [(f(q[1]) - f(q[0])) / iqr, (f(q[4]) - f(q[3])) / iqr], atol=0.02)  # fmt: skip
        assert f"median {q[2]:.4g}" in g.find(f"{ns}title").text
