"""What a hostile user tries on the newer features: each gets a clear error naming the argument, or works."""

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from sampling import CubeMap, Profile, Sampler, Texture, sample, sample_cube, texel_trace, texel_trace_cube
from sampling._outdir import StagedFolder
from sampling.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def texture():
    return Texture(np.random.default_rng(3).random((16, 16, 3)))


# ---- arguments accepted as they come ----------------------------------------------------------------


def test_brilinear_past_float32_is_refused():
    with pytest.raises(ValueError, match="brilinear"):
        Profile(brilinear=3.5e38)  # inf in float32: the float32 kernel would read another level than float64
    assert Profile(brilinear=3.4e38).brilinear == 3.4e38


@pytest.mark.parametrize("field", ["per_quad_lod", "bias_under_grad"])
@pytest.mark.parametrize("value", ["False", 1, None, [True]])
def test_profile_booleans_are_booleans(field, value):
    with pytest.raises(ValueError, match=field):
        Profile(**{field: value})
    assert getattr(Profile(**{field: np.bool_(True)}), field) is True


@pytest.mark.parametrize("kind", ["bilinear", "bspline", "gaussian"])
def test_a_stochastic_sampler_refuses_what_it_would_ignore(kind):
    with pytest.raises(ValueError, match="max_anisotropy"):
        Sampler(stochastic=kind, max_anisotropy=8)
    for min_filter in ("ewa", "cubic", "bspline", "cubic_mipmap_linear", "bspline_mipmap_linear"):
        with pytest.raises(ValueError, match="min_filter"):
            Sampler(stochastic=kind, min_filter=min_filter)
    Sampler(stochastic=kind, min_filter="nearest_mipmap_linear")
    Sampler(stochastic="ewa", max_anisotropy=8)  # EWA's own clamp


@pytest.mark.parametrize("mask", [np.full((4, 4), 0.5 + 0.25j), np.array([["a", "b"], ["c", "d"]]),
                                  np.array([[object(), 0.5], [0.5, 0.5]], dtype=object)], ids=["complex", "str", "obj"])
def test_noise_masks_of_other_than_real_numbers_are_refused_by_name(texture, mask):
    s = Sampler(stochastic="bilinear")
    with pytest.raises(ValueError, match="noise: expected a real-valued mask"):
        sample(texture, s, np.full((4, 2), 0.3), seed=1, noise=mask)


def test_texel_trace_takes_the_empty_batch_sample_takes(texture):
    s = Sampler(min_filter="linear_mipmap_linear")
    none = np.zeros((0, 2))
    assert sample(texture, s, none, none, none).shape == (0, 3)
    trace = texel_trace(texture, s, none, none, none)
    assert trace.num_samples == 0 and trace.sample.shape == (0,) and list(trace.row_starts()) == [0]
    cube = CubeMap(np.random.default_rng(4).random((6, 8, 8, 3)))
    d = np.zeros((0, 3))
    assert sample_cube(cube, s, d, d, d).shape == (0, 3)
    assert texel_trace_cube(cube, s, d, d, d).num_samples == 0


def test_cubic_filters_run_under_a_profile_as_docs_filters_md_says(texture):
    uv = np.random.default_rng(5).random((8, 2))
    out = sample(texture, Sampler(min_filter="cubic", profile="hw8"), uv, lod=0.0)
    assert out.shape == (8, 3) and np.all(np.isfinite(out))
    text = ROOT.joinpath("docs", "filters.md").read_text()
    cubic = text[text.index("`cubic` / `bspline` filter level 0"):][:1200]
    assert "refused" not in cubic and "Under a non-spec\nprofile they take its knobs" in cubic


# ---- the command line ------------------------------------------------------------------------------------


def _one_line_error(capsys, words: str) -> None:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


def test_a_bad_texsim_threads_is_a_usage_error(monkeypatch, capsys):
    monkeypatch.setenv("TEXSIM_THREADS", "abc")
    assert main(["stress", "--group", "sizes"]) == 2
    _one_line_error(capsys, "TEXSIM_THREADS: expected a positive whole number")


def test_python_m_sampling_cli_reports_usage_errors_in_one_line():
    got = subprocess.run([sys.executable, "-m", "sampling.cli", "render", "--size", "0x0"], capture_output=True,
                         text=True, check=False, cwd=ROOT)
    assert got.returncode == 2 and "Traceback" not in got.stderr, got.stderr
    assert got.stderr.strip().splitlines() == ["texsim: error: --size: expected WxH with positive integers "
                                               "(e.g. 640x480), got '0x0'"]


@pytest.mark.parametrize("flag,value", [("--spp", "0"), ("--seed", "-1")])
def test_spp_and_seed_are_checked_as_flags_before_the_scene_loads(tmp_path, capsys, flag, value):
    missing = str(tmp_path / "no-such-scene.json")  # loading it would be the first error otherwise
    assert main(["render", "--scene", missing, "--filter", "stochastic-bilinear", flag, value,
                 "--out", str(tmp_path / "x.png")]) == 2  # fmt: skip
    _one_line_error(capsys, f"error: {flag}: expected an integer")


def test_an_empty_out_is_refused_not_render_png(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["render", "--scene", "plane", "--size", "8x6", "--out", ""]) == 2
    _one_line_error(capsys, "--out: expected an image file name")
    assert os.listdir(tmp_path) == []


def test_render_writes_through_a_link_to_a_file(tmp_path, capsys):
    target, link = tmp_path / "real.npy", tmp_path / "link.npy"
    np.save(target, np.zeros(1))
    link.symlink_to(target)
    assert main(["render", "--scene", "plane", "--size", "8x6", "--out", str(link)]) == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert np.load(target).shape == (6, 8, 3)
    assert sorted(os.listdir(tmp_path)) == ["link.npy", "real.npy"]


def test_a_report_folder_behind_a_link_is_replaced_through_it(tmp_path):
    target, link = tmp_path / "reports" / "today", tmp_path / "latest"
    target.mkdir(parents=True)
    (target / "results.json").write_text('{"old": true}')
    link.symlink_to(target, target_is_directory=True)
    with StagedFolder(link) as folder:
        pathlib.Path(folder.staging(), "results.json").write_text('{"new": true}')
        folder.commit()
    assert link.is_symlink() and (link / "results.json").read_text() == '{"new": true}'
    assert sorted(os.listdir(tmp_path)) == ["latest", "reports"]
    assert os.listdir(target.parent) == ["today"]  # no staging or old folder left beside the target


def test_render_with_given_rays_refuses_size_and_derivatives():
    from sampling.scene import cast_rays, load_scene, render

    scene = load_scene("plane").with_resolution(8, 6)
    rays = cast_rays(scene)
    assert render(scene, rays=rays).image.shape[:2] == (6, 8)
    with pytest.raises(ValueError, match="size"):
        render(scene, rays=rays, size=(16, 12))
    with pytest.raises(ValueError, match="derivatives"):
        render(scene, rays=rays, derivatives="coarse")
