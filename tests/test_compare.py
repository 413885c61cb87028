"""texsim compare: the report's JSON and HTML, opened in a browser, and its argument errors."""

import json
import math
import os
import shutil

import pytest

from sampling.cli import main
from sampling.report import available_configs

SIZE = "48x32"


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    argv = ["compare", "--scene", "plane", "--size", SIZE, "--repeats", "2", "--truth-strata", "32", "--out", str(out)]
    assert main(argv) == 0
    return out


def test_results_json_has_every_filter_with_finite_numbers(report_dir):
    report = json.loads((report_dir / "results.json").read_text())
    names = [r["name"] for r in report["results"]]
    assert names == [c.name for c in available_configs()]
    for r in report["results"]:
        timing = ("time_s", "time_s_min", "time_s_q1", "time_s_q3", "ns_per_pixel", "overhead_s", "compile_s", "wall_s")
        for key in (*timing, "texels_per_pixel", "rmse", "ssim", "flip", "rmse_gaussian"):
            assert isinstance(r[key], float) and math.isfinite(r[key]), (r["name"], key)
        assert r["time_s_min"] <= r["time_s_q1"] <= r["time_s"] <= r["time_s_q3"], r["name"]
        assert r["lookups"] == 48 * 32
        assert isinstance(r["psnr"], float)
    assert report["settings"]["width"] == 48 and report["settings"]["height"] == 32
    assert report["versions"]["texsim"] and report["device"] == "cpu"
    assert report["skipped"] and report["pareto_front"]


def test_errors_fall_in_the_expected_order_on_the_plane(report_dir):
    rmse = {r["name"]: r["rmse"] for r in json.loads((report_dir / "results.json").read_text())["results"]}
    assert rmse["trilinear"] < rmse["bilinear"] < rmse["nearest"] * 1.001
    assert rmse["linear_mipmap_nearest"] < rmse["nearest_mipmap_nearest"]
    assert rmse["aniso16-gl"] < rmse["aniso4-gl"] < rmse["trilinear"]


def test_every_referenced_image_exists(report_dir):
    import re

    html = (report_dir / "index.html").read_text()
    srcs = re.findall(r'src="([^"]+)"', html)
    assert len(srcs) > 20
    for src in srcs:
        assert not os.path.isabs(src) and (report_dir / src).is_file(), src


def test_report_opens_in_a_browser_with_every_image_decoded(report_dir):
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.skip("no chromium on this machine (.ci/run installs Debian's chromium)")
    from playwright.sync_api import sync_playwright

    args = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run"]  # fmt: skip
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=args)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto((report_dir / "index.html").as_uri())
        page.wait_for_load_state("load")
        images = page.evaluate("Array.from(document.images).map(i => [i.getAttribute('src'), i.naturalWidth])")
        page.screenshot(path=str(report_dir / "screenshot.png"), full_page=True)
        browser.close()
    assert images and all(w > 0 for _, w in images), [s for s, w in images if w == 0]
    assert (report_dir / "screenshot.png").stat().st_size > 10_000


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
            "--size", "32x24", "--repeats", "1", "--truth-strata", "16", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    report = json.loads((out / "results.json").read_text())
    assert [r["name"] for r in report["results"]] == ["bilinear", "trilinear"]
    assert "of 6 mip levels" in report["skipped"]["mip levels of checker"]  # the 32x32 image, not the 512² raster


def test_warnings_print_once_as_one_line(tmp_path, capsys):
    argv = ["compare", "--scene", "default", "--filters", "trilinear,sat", "--size", "24x16", "--repeats", "1",
            "--truth-strata", "16", "--out", str(tmp_path / "rep")]  # fmt: skip
    assert main(argv) == 0
    lines = [ln.strip("\r ") for ln in capsys.readouterr().err.replace("\r", "\n").splitlines()]
    sat = [ln for ln in lines if "no SAT filter" in ln]
    assert sat == ["warning: cube maps have no SAT filter yet: mirror and background lookups use trilinear"], sat
    assert not any("CUDA driver" in ln or ln.startswith(("  ", "return ", "color, st")) for ln in lines)
