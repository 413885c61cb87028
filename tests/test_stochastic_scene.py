"""Stochastic filtering in scenes (filtering after shading) and the report's error-vs-spp study."""

import numpy as np
import pytest
from test_stochastic import assert_unbiased

from sampling import Sampler, Texture, sample
from sampling.scene import render

SIZE = (40, 28)


def test_a_pixel_draws_the_same_numbers_whatever_subset_is_shaded():
    tex = Texture(np.random.default_rng(0).random((16, 16, 3)).astype(np.float32))
    rng = np.random.default_rng(1)
    uv = rng.random((12, 20, 2))
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="gaussian", stochastic_lod=True)
    y, x = np.mgrid[0:12, 0:20]
    pixel = np.stack([x, y], -1)
    full = sample(tex, s, uv, lod=1.2, seed=3, spp=2, noise="blue", pixel=pixel)
    pick = rng.permutation(12 * 20)[:50]
    part = sample(tex, s, uv.reshape(-1, 2)[pick], lod=1.2, seed=3, spp=2, noise="blue",
                  pixel=pixel.reshape(-1, 2)[pick])
    np.testing.assert_array_equal(part, full.reshape(-1, 3)[pick])
    # without pixels, a grid's sample index is its place in the grid: the same draws
    np.testing.assert_array_equal(sample(tex, s, uv, lod=1.2, seed=3, spp=2, noise="blue"), full)
    with pytest.raises(ValueError, match="^pixel:"):
        sample(tex, s, uv, lod=1.2, seed=3, pixel=pixel[..., :1])
    with pytest.raises(ValueError, match="^pixel:"):
        sample(tex, Sampler(), uv, lod=1.2, pixel=pixel)


@pytest.fixture(scope="module")
def base():
    return render("default", filter="trilinear", size=SIZE)


def test_scene_mean_over_seeds_is_the_deterministic_render(base):
    """Textured and mirror pixels alike: the 1-spp renders' mean is trilinear's render."""
    runs = np.stack([render("default", filter="stochastic-bilinear-lod", rays=base.rays, seed=s).image
                     for s in range(128)])  # fmt: skip
    looked_up = base.texels > 0
    assert_unbiased(runs[:, looked_up], base.image[looked_up])


def test_mirror_and_background_lookups_are_stochastic(base):
    r = render("default", filter="stochastic-bilinear-lod", rays=base.rays, seed=1, spp=8)
    names = r.scene.material_names
    mirror = [k for k, n in enumerate(names) if r.scene.materials[n].kind == "mirror"]
    assert mirror, "the default scene has a mirror"
    on_mirror = np.isin(r.rays.material_id, mirror)
    assert on_mirror.any()
    np.testing.assert_array_equal(r.texels[on_mirror], 8)  # one texel per estimate, stochastic LOD
    np.testing.assert_array_equal(r.texels[r.rays.prim_id < 0], 8)
    np.testing.assert_array_equal(r.probes[r.texels > 0], 8)


def test_render_rejects_stochastic_arguments_of_a_deterministic_filter(base):
    with pytest.raises(ValueError, match="^spp:"):
        render("default", filter="trilinear", rays=base.rays, spp=4)
    with pytest.raises(ValueError, match="^filter:"):
        render("default", filter="stochastic-box", rays=base.rays)


STUDY_SEEDS = 8  # the report's 2 seeds would let a bias of 0.79 of the per-pixel noise through
STUDY_SPP = (1, 64)


@pytest.fixture(scope="module")
def study():
    """The comparison's study at 8 seeds (spp 1 and 64), and the inputs it was given."""
    from sampling.report import run_comparison, runner, select_configs
    from sampling.report.stochastic import stochastic_study

    given = []

    def recorded(*args, **kwargs):
        given.append(args)
        return stochastic_study(*args, **{**kwargs, "spp": STUDY_SPP, "seeds": STUDY_SEEDS})

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(runner, "stochastic_study", recorded)
        cmp = run_comparison("plane", select_configs("trilinear,ewa,bspline,stochastic"), size=(32, 24), repeats=1,
                             truth_max_strata=16, truth_cache=False)  # fmt: skip
    return cmp.stochastic["rows"], given[0]


def bias_bound(row: dict) -> float:
    """What bias an unbiased estimator stays under: bias² = floor² (1 ± √(2/P)) over P pixels; 6 of those."""
    pixels = row["pixels"] - row["pixels_skipped"]
    return row["bias_floor"] * np.sqrt(1 + 6 * np.sqrt(2 / pixels)) + 1e-6


def test_the_study_separates_bias_and_noise(study):
    from sampling.report.stochastic import NOISES

    rows, _ = study
    assert len(rows) == 3 * len(NOISES) * len(STUDY_SPP)
    assert {r["deterministic"] for r in rows} == {"trilinear", "ewa", "bspline"}
    for r in rows:
        assert r["seeds"] == STUDY_SEEDS
        assert r["texels_per_pixel"] == pytest.approx(r["spp"])  # stochastic LOD: one texel per estimate
        assert r["bias"] <= bias_bound(r), r  # unbiased: mean − filter is the seeds' noise
    for f in ("stochastic-bilinear", "stochastic-bspline", "stochastic-ewa"):
        white = {r["spp"]: r for r in rows if r["filter"] == f and r["noise"] == "white"}
        ratio = white[1]["std"] / white[64]["std"]
        assert 8 / 1.3 <= ratio <= 8 * 1.3, (f, ratio)  # std falls as 1/sqrt(spp)
        assert white[64]["rmse"] < white[1]["rmse"]


@pytest.mark.parametrize("offset", [0.0, 0.05])
def test_the_studys_bias_tells_a_lod_offset_of_005(study, monkeypatch, offset):
    """At 64 seeds of 64 spp the bias bound passes the estimator and fails it against its
    deterministic filter at λ + 0.05 (a bias of ~0.1 of the 64-spp noise per pixel)."""
    from sampling.report import stochastic
    from sampling.report.replay import replay_frame
    from sampling.scene.render import sampler_overrides

    real = stochastic._deterministic

    def shifted(config, runs, batches):
        name, _ = real(config, runs, batches)
        sampler = {**sampler_overrides(name), "lod_bias": offset}
        return name, replay_frame(batches, sampler, config.seamless).image.astype(np.float64)

    monkeypatch.setattr(stochastic, "_deterministic", shifted)
    _, given = study
    configs = [c for c in given[0] if c.name == "stochastic-bilinear"]
    rows = stochastic.stochastic_study(configs, *given[1:], spp=(64,), seeds=64)["rows"]
    said = [(r["noise"], r["bias"], bias_bound(r)) for r in rows]
    assert len(rows) == 2 and all((r["bias"] > bias_bound(r)) == (offset > 0) for r in rows), said


def test_large_images_sweep_a_regular_grid_of_about_19200_pixels():
    from sampling.report.stochastic import FULL_STUDY_PIXELS, study_pixels

    assert study_pixels((24, 32)).all() and study_pixels((120, 160)).all()
    big = study_pixels((400, 640))  # every 4th row and column
    assert big.sum() == 100 * 160 and big[0, 0] and big[4, 4] and not big[0, 1] and not big[1, 0] and not big[2, 2]
    for shape in ((200, 320), (400, 640), (1080, 1920), (121, 160)):
        assert FULL_STUDY_PIXELS / 2.5 <= study_pixels(shape).sum() <= FULL_STUDY_PIXELS * 1.6, shape


def test_render_command_takes_spp_seed_noise_for_stochastic_filters_only(tmp_path, capsys):
    from sampling.cli import main

    out = tmp_path / "r.npy"
    argv = ["render", "--scene", "plane", "--size", "24x16", "--out", str(out)]
    assert main([*argv, "--filter", "stochastic-bilinear", "--spp", "3", "--seed", "2", "--noise", "blue"]) == 0
    image = np.load(out)
    again = render("plane", filter="stochastic-bilinear", size=(24, 16), seed=2, spp=3, noise="blue").image
    np.testing.assert_array_equal(image, again)
    assert main([*argv, "--filter", "trilinear", "--spp", "3"]) == 2
    assert "--spp:" in capsys.readouterr().err
