"""texsim compare: the report's JSON and HTML, opened in a browser, and its argument errors."""

import json
import math
import os
import shutil

import pytest
from requires import unavailable

from sampling.cli import main
from sampling.report import available_configs
from sampling.report.configs import default_configs, studies, with_lod_sources

SIZE = "48x32"


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    argv = ["compare", "--scene", "plane", "--size", SIZE, "--repeats", "2", "--truth-strata", "32", "--out", str(out),
            "--all"]  # fmt: skip
    assert main(argv) == 0
    return out


def test_results_json_has_every_filter_with_finite_numbers(report_dir):
    report = json.loads((report_dir / "results.json").read_text())
    names = [r["name"] for r in report["results"]]
    assert names == [c.name for c in with_lod_sources(available_configs(), None)]
    for r in report["results"]:
        timing = ("time_s", "time_s_min", "time_s_q1", "time_s_q3", "ns_per_pixel", "overhead_s", "compile_s", "wall_s")
        for key in (*timing, "texels_per_pixel", "rmse", "ssim", "flip", "rmse_gaussian"):
            assert isinstance(r[key], float) and math.isfinite(r[key]), (r["name"], key)
        assert r["time_s_min"] <= r["time_s_q1"] <= r["time_s"] <= r["time_s_q3"], r["name"]
        assert r["lookups"] == 48 * 32
        assert isinstance(r["psnr"], float)
    assert report["settings"]["width"] == 48 and report["settings"]["height"] == 32
    assert report["versions"]["texsim"] and report["device"] == "cpu"
    assert report["skipped"] and report["pareto_front"] and report["pareto_front_gaussian"]
    assert report["settings"]["studies"] == list(studies())
    assert report["stochastic"]["rows"] and report["lod_sources"]  # every study's own results are there


def test_a_default_run_keeps_the_chosen_set_and_names_the_studies_it_skipped(tmp_path, capsys):
    out = tmp_path / "rep"
    argv = ["compare", "--scene", "plane", "--size", "32x24", "--repeats", "1", "--truth-strata", "16",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    report = json.loads((out / "results.json").read_text())
    names = [r["name"] for r in report["results"]]
    assert names == [c.name for c in default_configs()] and len(names) >= 12
    for r in report["results"]:
        for key in ("time_s", "time_s_q1", "time_s_q3", "rmse", "rmse_gaussian", "texels_per_pixel",
                    "dram_bytes_per_pixel", "time_s_textured"):  # fmt: skip
            assert isinstance(r[key], float) and math.isfinite(r[key]), (r["name"], key)
    assert report["settings"]["studies"] == [] and not report["stochastic"] and not report["lod_sources"]
    assert report["settings"]["timing"]["rank_key"] == "time_s_textured"
    page = (out / "index.html").read_text()
    for name in studies():
        assert f"--study {name}</code>" in page, name
    assert "Times ranked" in page
    # the console: the bar (on stderr), one summary line and the report's path; warnings only in the report
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("texsim compare: ") and lines[1].startswith("report: "), lines
    assert "warning:" not in capsys.readouterr().err


def test_a_study_adds_its_configurations_and_an_unknown_one_is_refused(tmp_path, capsys):
    out = tmp_path / "rep"
    argv = ["compare", "--scene", "plane", "--size", "24x16", "--repeats", "1", "--truth-strata", "16",
            "--study", "bc,profiles", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    report = json.loads((out / "results.json").read_text())
    names = [r["name"] for r in report["results"]]
    assert {"trilinear-bc1", "aniso16-gl-bc1", "profile-hw8"} <= set(names) and "bspline" not in names
    assert report["settings"]["studies"] == ["bc", "profiles"]
    assert "--study bc,profiles,stochastic" in (out / "index.html").read_text()
    capsys.readouterr()
    assert main(["compare", "--study", "bc,nope", "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--study: unknown study 'nope'; valid: " + ", ".join(studies()) in err[0], err


def test_results_json_has_each_filters_memory_traffic(report_dir):
    report = json.loads((report_dir / "results.json").read_text())
    rows = {r["name"]: r for r in report["results"]}
    model = report["settings"]["cache_model"]
    assert (model["size_bytes"], model["line_bytes"], model["ways"], model["layout"], model["texel_format"]) == (
        32768, 128, 2, "tiled", "rgba8") and model["order"] == "tiles"  # fmt: skip
    for name in ("nearest", "bilinear", "trilinear", "aniso16-gl"):
        r = rows[name]
        assert r["dram_bytes_per_pixel"] > 0 and 0 < r["cache_hit_rate"] <= 1 and r["unique_texels_per_pixel"] > 0
    assert rows["aniso16-gl"]["unique_texels_per_pixel"] > rows["trilinear"]["unique_texels_per_pixel"]
    assert rows["ewa"]["dram_bytes_per_pixel"] > 0  # EWA is traced too


def test_a_bc1_configuration_shows_what_compression_does_to_cost_and_error(report_dir):
    report = json.loads((report_dir / "results.json").read_text())
    rows = {r["name"]: r for r in report["results"]}
    for base in ("trilinear", "aniso16-gl"):
        plain, bc1 = rows[base], rows[f"{base}-bc1"]
        assert plain["texel_format"] is None and bc1["texel_format"] == "bc1"
        assert 0 < bc1["dram_bytes_per_pixel"] < plain["dram_bytes_per_pixel"]  # 4x4 texels in 8 bytes
        assert bc1["rmse"] != plain["rmse"] and bc1["texels_per_pixel"] == plain["texels_per_pixel"]
    compression = report["settings"]["cache_model"]["texture_compression"]
    assert compression and all(c["texel_format"] == "bc1" and c["rmse"] >= 0 for c in compression.values())


def test_results_json_says_what_ran_and_where(report_dir):
    from sampling.report.pareto import front_of_rows

    report = json.loads((report_dir / "results.json").read_text())
    rows = report["results"]
    rank = report["settings"]["timing"]["rank_key"]
    assert rank == "time_s_textured"  # the plane's lookups are all on textured surfaces
    assert report["pareto_front"] == [rows[i]["name"] for i in front_of_rows(rows, "rmse", rank)]
    assert report["pareto_front_gaussian"] == [rows[i]["name"] for i in front_of_rows(rows, "rmse_gaussian", rank)]
    m = report["machine"]
    assert m["cpu"] and m["texsim_threads"] >= 1 and m["versions"]["warp"]
    assert "compare" in report["command"] and "plane" in report["command"] and "48x32" in report["command"]
    desc = report["scene_description"]
    assert [p["material"] for p in desc["primitives"]] == ["checker", "zoneplate"]
    assert "512x512 texels" in desc["materials"][0]["what"]
    t = report["truth"]
    assert t["samples"] > 0 and t["samples_per_pixel"] > 0
    crops = report["crops"]
    assert crops[0]["label"] == "zone plate" and len(crops) >= 2
    for c in crops:
        assert 0 <= c["x0"] < c["x1"] <= 48 and 0 <= c["y0"] < c["y1"] <= 32


def test_errors_fall_in_the_expected_order_on_the_plane(report_dir):
    rmse = {r["name"]: r["rmse"] for r in json.loads((report_dir / "results.json").read_text())["results"]}
    assert rmse["trilinear"] < rmse["bilinear"] < rmse["nearest"] * 1.001
    assert rmse["linear_mipmap_nearest"] < rmse["nearest_mipmap_nearest"]
    assert rmse["aniso16-gl"] < rmse["aniso4-gl"] < rmse["trilinear"]


def test_lod_sources_are_runs_with_maps_and_percentiles(report_dir):
    report = json.loads((report_dir / "results.json").read_text())
    rows = {r["name"]: r for r in report["results"]}
    for name in ("trilinear", "aniso16-gl"):  # the default: these under every default source
        for src in ("fine", "cone", "cone_aniso"):
            assert rows[f"{name}@{src}"]["derivatives"] == src
        assert rows[name]["derivatives"] == "exact"
    assert "ewa@cone" not in rows and rows["ewa"]["derivatives"] == "exact"
    assert report["settings"]["lod_sources"] == {"sources": ["exact", "fine", "cone", "cone_aniso"],
                                                 "lambda": "λ of aniso16-gl"}  # fmt: skip
    stats = {s["source"]: s for s in report["lod_sources"]}
    assert list(stats) == ["fine", "cone", "cone_aniso"]
    for s in stats.values():
        assert s["p1"] <= s["p50"] <= s["p99"] and s["pixels"] > 0 and "checker" in s["by_material"]
    # On the receding ground the isotropic cone takes the major axis: λ above the anisotropic λ.
    assert stats["cone"]["by_material"]["checker"]["p50"] > stats["cone_aniso"]["by_material"]["checker"]["p50"] + 0.5
    page = (report_dir / "index.html").read_text()
    assert "id='lod-sources'" in page and "images/lod_source_cone_aniso.png" in page


def test_lod_sources_expand_the_chosen_filters():
    from sampling.report.configs import parse_sources, select_configs

    configs = select_configs("trilinear,ewa")
    default = [c.name for c in with_lod_sources(configs, parse_sources("default"))]
    assert default == ["trilinear", "trilinear@fine", "trilinear@cone", "trilinear@cone_aniso", "ewa"]
    chosen = with_lod_sources(configs, parse_sources(" cone_aniso, exact,cone_aniso"))
    assert [(c.name, c.derivatives) for c in chosen] == [
        ("trilinear@cone_aniso", "cone_aniso"), ("trilinear", "exact"),
        ("ewa@cone_aniso", "cone_aniso"), ("ewa", "exact"),
    ]  # fmt: skip
    assert chosen[0].sampler == configs[0].sampler and "ray cone" in chosen[0].description
    with pytest.raises(ValueError, match="no LOD source"):
        parse_sources(" , ")


def test_every_referenced_image_exists(report_dir):
    import re

    html = (report_dir / "index.html").read_text()
    srcs = re.findall(r'src="([^"]+)"', html)
    assert len(srcs) > 20
    for src in srcs:
        assert not os.path.isabs(src) and (report_dir / src).is_file(), src


CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]  # fmt: skip
# Every image's displayed size over its natural size: 1 or a whole number, never a fraction.
IMAGE_SIZES = """Array.from(document.images).map(i => ({src: i.getAttribute('src'), nw: i.naturalWidth,
    nh: i.naturalHeight, cw: i.clientWidth, ch: i.clientHeight, shown: i.getClientRects().length > 0,
    link: i.closest('a') ? i.closest('a').getAttribute('href') : null}))"""


@pytest.fixture(scope="module")
def browser():
    chromium = shutil.which("chromium")
    if chromium is None:
        unavailable("no chromium on this machine: apt-get install chromium (README)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        unavailable(f"playwright is not installed ({exc}): pip install -e '.[dev]'")

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        yield b
        b.close()


def _open(browser, report_dir, width):
    page = browser.new_page(viewport={"width": width, "height": 900})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto((report_dir / "index.html").as_uri())
    page.wait_for_load_state("load")
    return page, errors


def _assert_integer_zoom(images):
    assert images and all(i["nw"] > 0 and i["nh"] > 0 for i in images), [i["src"] for i in images if i["nw"] == 0]
    for i in images:
        if not i["shown"]:
            continue
        zx, zy = i["cw"] / i["nw"], i["ch"] / i["nh"]
        assert zx == zy and zx >= 1 and zx == int(zx), i


@pytest.mark.parametrize("width", [1400, 390])
def test_every_image_decodes_and_is_shown_unscaled_or_at_an_integer_zoom(browser, report_dir, width):
    page, errors = _open(browser, report_dir, width)
    images = page.evaluate(IMAGE_SIZES)
    page.screenshot(path=str(report_dir / f"screenshot-{width}.png"), full_page=True)
    overflow = page.evaluate("document.documentElement.scrollWidth - document.documentElement.clientWidth")
    page.close()
    _assert_integer_zoom(images)
    viewer = {"images/truth.png"} | {i["src"] for i in images if i["link"] is None}
    assert all(i["link"] == i["src"] for i in images if i["link"] is not None)  # a click opens the file
    assert len(viewer) <= 3, viewer  # only the A/B viewer's two images are not links
    assert not errors, errors
    assert overflow <= 1, "the page itself scrolls sideways; only image boxes may"
    assert (report_dir / f"screenshot-{width}.png").stat().st_size > 10_000


def test_the_ab_viewer_shows_a_b_or_both_as_asked(browser, report_dir):
    import imageio.v3 as iio
    import numpy as np

    page, errors = _open(browser, report_dir, 1000)
    stage = page.locator("#ab-stage")
    stage.scroll_into_view_if_needed()
    zoom = int(page.get_attribute("#ab-img-a", "width")) // 48
    src_a, src_b = page.get_attribute("#ab-img-a", "src"), page.get_attribute("#ab-img-b", "src")
    loaded = "Array.from(document.querySelectorAll('#ab-stage img')).every(i => i.complete && i.naturalWidth > 0)"

    def shot():
        page.wait_for_function(loaded)
        box = stage.bounding_box()  # images snap to whole pixels; the box may not (line heights)
        clip = {"x": round(box["x"]), "y": round(box["y"]), "width": 48 * zoom, "height": 32 * zoom}
        return iio.imread(page.screenshot(clip=clip))[..., :3].astype(float)

    def file(src):
        img = iio.imread(report_dir / src)[..., :3].astype(float)
        return np.repeat(np.repeat(img, zoom, axis=0), zoom, axis=1)

    a, b = file(src_a), file(src_b)
    slid = shot()
    page.fill("#ab-pos", "0")  # B over the whole width
    only_b = shot()
    page.check("input[name=ab-mode][value=flip]")
    flipped_b = shot()
    page.click("#ab-flip")
    flipped_a = shot()
    page.select_option("#ab-b", index=3)
    new_b = page.get_attribute("#ab-img-b", "src")
    page.select_option("#ab-zoom", "2")
    zoomed = page.evaluate(
        "[document.getElementById('ab-img-a').clientWidth, document.getElementById('ab-img-a').naturalWidth]"
    )
    page.close()
    close = lambda x, y: np.abs(x - y).mean() < 2.0  # noqa: E731 - colour management may move a code or two
    half = 24 * zoom
    assert src_a != src_b and not close(a, b)
    assert close(slid[:, : half - zoom], a[:, : half - zoom]) and close(slid[:, half + zoom :], b[:, half + zoom :])
    assert close(only_b, b) and close(flipped_b, b) and close(flipped_a, a)
    assert new_b != src_b and new_b.endswith(".png")
    assert zoomed[0] == 2 * zoomed[1]
    assert not errors, errors


def test_the_results_table_sorts_on_a_click(browser, report_dir):
    page, errors = _open(browser, report_dir, 1400)
    col = "#results-table tbody tr td:nth-child({})"
    heads = page.locator("#results-table thead th").all_inner_texts()
    rmse = heads.index("RMSE (box truth)") + 1
    values = lambda: [float(v) for v in page.eval_on_selector_all(col.format(rmse), "t => t.map(c => c.dataset.v)")]  # noqa: E731
    page.click(f"#results-table thead th:nth-child({rmse})")
    up = values()
    page.click(f"#results-table thead th:nth-child({rmse})")
    down = values()
    page.click("#results-table thead th:nth-child(1)")
    names = page.eval_on_selector_all(col.format(1), "t => t.map(c => c.textContent)")
    page.close()
    assert up == sorted(up) and down == sorted(up, reverse=True) and len(set(up)) > 3
    assert names == sorted(names)
    assert not errors, errors


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--filters", "bogus"], "--filters: unknown filter 'bogus'"),
        (["--scene", "nowhere"], "--scene"),
        (["--size", "12"], "--size"),
        (["--repeats", "0"], "--repeats"),
        (["--out", "FILE/sub"], "--out"),
        (["--device", "cuda:9"], "--device"),
        (["--texture", "/nonexistent.png"], "--texture"),
        (["--cache", "32K,96"], "--cache: line_bytes"),
        (["--derivatives", "exact,cones"], "--derivatives: unknown LOD source 'cones'"),
    ],
)
def test_bad_arguments_fail_fast_with_one_line(args, needle, capsys, tmp_path):
    out = tmp_path / "never"
    (tmp_path / "FILE").write_text("a file, not a folder")
    args = [str(tmp_path / a) if a.startswith("FILE") else a for a in args]
    argv = ["compare", *args] if "--out" in args[:1] else ["compare", "--out", str(out), *args]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not out.exists()


def test_texture_option_replaces_the_scene_textures(tmp_path):
    import imageio.v3 as iio
    import numpy as np

    img = np.zeros((32, 32, 3), np.uint8)
    img[:, :16] = 255
    iio.imwrite(tmp_path / "half.png", img)
    out = tmp_path / "rep"
    argv = ["compare", "--scene", "plane", "--texture", str(tmp_path / "half.png"), "--filters", "bilinear,trilinear",
            "--derivatives", "exact", "--size", "32x24", "--repeats", "1", "--truth-strata", "16",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    report = json.loads((out / "results.json").read_text())
    assert [r["name"] for r in report["results"]] == ["bilinear", "trilinear"]
    assert "of 6 mip levels" in report["skipped"]["mip levels of checker"]  # the 32x32 image, not the 512² raster


def test_the_report_shows_timing_spreads_truth_details_warnings_and_the_command(tmp_path):
    import numpy as np

    from sampling.report import run_comparison, select_configs, write_report

    cmp = run_comparison("plane", select_configs("nearest,trilinear"), size=(32, 24), repeats=1, truth_max_strata=16)
    for k, r in enumerate(cmp.runs):  # the fields the timing replay records
        t = r.numbers["time_s"]
        r.numbers.update(
            time_s_min=0.8 * t, time_s_q1=0.9 * t, time_s_q3=1.1 * t, ns_per_pixel=10.0 + k, overhead_s=1e-4
        )
    t = cmp.truth
    t.samples_map = np.full(t.reference.stderr.shape, 64)
    t.samples, t.samples_cap, t.seconds, t.stderr_target = int(t.samples_map.sum()), 10**6, 2.0, 1e-3
    t.cached, t.early_share = True, 0.75
    cmp.warnings = ["Warp: no CUDA driver, running on the CPU"]
    cmp.command = "texsim compare --scene plane --filters nearest,trilinear --size 32x24"
    report = write_report(cmp, str(tmp_path))
    page = (tmp_path / "index.html").read_text()
    assert report["command"] == cmp.command and not report["command_rebuilt"] and cmp.command in page
    assert report["warnings"] == cmp.warnings and cmp.warnings[0] in page
    truth = report["truth"]
    assert truth["samples"] == 64 * 32 * 24 and truth["samples_per_second"] == truth["samples"] / 2.0
    assert truth["cached"] is True and "read from the truth cache" in page and "75.0 %" in page
    saved = report["skipped"]["truth samples (box)"]
    assert f"{10**6 - 64 * 32 * 24:,} of {10**6:,}" in saved
    assert (tmp_path / "images" / "truth_samples.png").is_file()
    q1, q3 = (cmp.runs[0].numbers[k] * 1e3 for k in ("time_s_q1", "time_s_q3"))
    assert f"{q1:.3g}–{q3:.3g}" in page
    assert "no timing quartiles recorded" not in page


def test_warnings_print_once_as_one_line(tmp_path, capsys):
    argv = ["compare", "--scene", "default", "--filters", "trilinear,sat", "--size", "24x16", "--repeats", "1",
            "--truth-strata", "16", "--out", str(tmp_path / "rep"), "--verbose"]  # fmt: skip
    assert main(argv) == 0
    lines = [ln.strip("\r ") for ln in capsys.readouterr().err.replace("\r", "\n").splitlines()]
    sat = [ln for ln in lines if "no SAT filter" in ln]
    assert sat == ["warning: cube maps have no SAT filter yet: mirror and background lookups use trilinear"], sat
    assert not any("CUDA driver" in ln or ln.startswith(("  ", "return ", "color, st")) for ln in lines)


def test_a_report_folder_is_one_texsim_may_replace(report_dir):
    """Every top-level entry a report writes is one the staged folder recognises, so a rerun into the
    same --out replaces it instead of refusing it as someone else's folder."""
    from sampling._outdir import REPORT_ENTRIES

    written = {f for f in os.listdir(report_dir) if not f.startswith("screenshot-")}  # the browser tests' own
    assert written <= REPORT_ENTRIES, sorted(written - REPORT_ENTRIES)
