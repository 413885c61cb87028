"""Bad input at every public boundary: errors that name the argument, or a documented defined result."""

import numpy as np
import pytest

import sampling
from sampling import Sampler, Texture

TEX = Texture(np.random.default_rng(0).random((8, 8, 2)).astype(np.float32))
UV = np.full((3, 2), 0.3)


@pytest.mark.parametrize("arg", ["uv", "duv_dx", "duv_dy", "lod"])
def test_float64_values_beyond_float32_range_are_rejected(arg):
    """1e39 is finite in float64 but inf once cast to float32: it must not sample texel 0 silently."""
    big = np.full((3, 2), 1e39)
    kwargs = {"uv": UV, "duv_dx": None, "duv_dy": None, "lod": None}
    if arg == "lod":
        kwargs["lod"] = np.full(3, 1e39)
    elif arg == "uv":
        kwargs["uv"] = big
    else:
        kwargs["duv_dx"] = kwargs["duv_dy"] = np.zeros((3, 2))
        kwargs[arg] = big
    with pytest.raises(ValueError, match=f"^{arg}: contains [36] non-finite.*float32 range"):
        sampling.sample(TEX, Sampler(), kwargs.pop("uv"), **{k: v for k, v in kwargs.items() if k != "lod"},
                        lod=kwargs["lod"])  # fmt: skip


def test_float64_precision_accepts_what_float64_can_hold():
    got = sampling.sample(TEX, Sampler(min_filter="nearest", mag_filter="nearest"), np.array([[1e39, 0.3]]),
                          precision="float64")  # fmt: skip
    assert np.isfinite(got).all()


def test_texel_data_beyond_float32_range_is_rejected():
    with pytest.raises(ValueError, match="^data: contains non-finite.*float32 range"):
        Texture(np.array([[1e39, 0.0]]))
    with pytest.raises(ValueError, match=r"^mip_levels\[0\]: contains non-finite"):
        Texture(np.zeros((2, 2)), mip_levels=[np.array([[-1e39]])])


def _png_bytes(tmp_path):
    import imageio.v3 as iio

    path = tmp_path / "full.png"
    iio.imwrite(path, (np.random.default_rng(1).random((32, 32, 3)) * 255).astype(np.uint8))
    return path.read_bytes()


@pytest.mark.parametrize("cut", [0, 8, 40, 0.5])
def test_truncated_or_empty_files_name_the_file(tmp_path, cut):
    data = _png_bytes(tmp_path)
    path = tmp_path / "cut_file.png"
    path.write_bytes(data[: int(cut * len(data)) if isinstance(cut, float) else cut])
    with pytest.raises(ValueError, match="cut_file.png"):
        Texture.from_file(path)


def test_files_that_are_not_textures_name_the_file(tmp_path):
    import imageio.v3 as iio

    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(ValueError, match="notes.txt"):
        Texture.from_file(tmp_path / "notes.txt")
    with pytest.raises(FileNotFoundError, match="a_folder"):
        (tmp_path / "a_folder.png").mkdir()
        Texture.from_file(tmp_path / "a_folder.png")
    iio.imwrite(tmp_path / "anim.gif", np.zeros((3, 8, 8, 3), np.uint8))  # frames: 4-D pixels
    with pytest.raises(ValueError, match=r"anim.gif is not a usable texture: data: expected shape"):
        Texture.from_file(tmp_path / "anim.gif")


@pytest.mark.parametrize("border", ["abcd", None, (1, 2, 3, "x"), 5.0])
def test_border_color_that_is_not_numbers_names_the_argument(border):
    with pytest.raises(ValueError, match="^border_color: expected 4 finite floats"):
        Sampler(border_color=border)


@pytest.mark.parametrize("min_filter", ["nearest_mipmap_nearest", "linear_mipmap_nearest", "linear_mipmap_linear"])
@pytest.mark.parametrize("min_lod,max_lod", [(np.inf, np.inf), (-np.inf, np.inf), (-np.inf, -np.inf)])
def test_infinite_lod_clamps_give_the_defined_level(min_filter, min_lod, max_lod):
    """GL accepts any float for TEXTURE_MIN/MAX_LOD: ±inf clamps λ to the last level / magnification."""
    rng = np.random.default_rng(2)
    levels = [rng.random((h, w, 1)).astype(np.float32) for w, h in sampling.mipmap.level_sizes(8, 8)]
    tex = Texture(levels[0], mip_levels=levels[1:])
    s = Sampler(min_filter=min_filter, mag_filter="nearest", min_lod=min_lod, max_lod=max_lod)
    got, st = sampling.sample(tex, s, np.array([[0.3, 0.6]]), lod=2.0, stats=True)
    if min_lod == np.inf:  # λ = +inf: minification on the last level (1x1)
        assert st.lod[0] == np.inf
        np.testing.assert_allclose(got[0], levels[-1][0, 0], rtol=1e-6)
    elif max_lod == np.inf:
        assert st.lod[0] == 2.0
    else:  # λ = −inf: magnification, NEAREST on level 0 at texel (2, 4)
        assert st.lod[0] == -np.inf
        assert got[0, 0] == levels[0][4, 2, 0]


def test_numpy_scalars_are_numbers_but_bools_are_not():
    s = Sampler(lod_bias=np.float32(1.5), min_lod=np.int64(-2), max_lod=np.float64(7), max_anisotropy=np.int32(4))
    assert (s.lod_bias, s.min_lod, s.max_lod, s.max_anisotropy) == (1.5, -2.0, 7.0, 4.0)
    assert all(type(v) is float for v in (s.lod_bias, s.min_lod, s.max_lod, s.max_anisotropy))
    e = Sampler(ewa_max_texels=np.int64(16)).ewa_max_texels
    assert e == 16 and type(e) is int
    with pytest.raises(ValueError, match="^ewa_max_texels: "):
        Sampler(ewa_max_texels=np.bool_(True))
    for bad in (True, np.bool_(True), None, "1", np.float32("nan")):
        with pytest.raises(ValueError, match="^lod_bias: expected a number"):
            Sampler(lod_bias=bad)


def test_mipchain_arguments():
    chain = TEX.mipmaps()
    for k, exc in ((1.5, TypeError), ("a", TypeError), (True, TypeError), (-1, ValueError), (99, ValueError)):
        with pytest.raises(exc, match="^k: "):
            chain.level(k)
    assert chain.level(np.int64(1)).shape == (4, 4, 2)
    with pytest.raises(ValueError, match="^precision: "):
        chain.storage(2, "float16", "cpu")
    bad_levels = [([[1.0]], TypeError), (np.zeros((4, 4)), TypeError), (np.zeros((4, 4), np.float32), ValueError),
                  (np.zeros((0, 4, 1), np.float32), ValueError), (np.zeros((4, 4, 5), np.float32), ValueError)]
    for bad, exc in bad_levels:
        with pytest.raises(exc, match="^level0: "):
            sampling.MipChain(bad)


@pytest.mark.parametrize(
    "make,match",
    [
        (lambda p: p.checkerboard().raster(0), "^width: "),
        (lambda p: p.checkerboard().raster(-3), "^width: "),
        (lambda p: p.checkerboard().raster(2.5), "^width: "),
        (lambda p: p.checkerboard().raster(4, 0), "^height: "),
        (lambda p: p.checkerboard(checks=0), "^checks: "),
        (lambda p: p.checkerboard(high=float("inf")), "^high: "),
        (lambda p: p.zone_plate(k=float("nan")), "^k: "),
        (lambda p: p.noise(octaves=0), "^octaves: "),
        (lambda p: p.noise(channels=0), "^channels: "),
        (lambda p: p.noise(channels=5), "^channels: "),
    ],
)
def test_procedural_arguments(make, match):
    from sampling import procedural

    with pytest.raises(ValueError, match=match):
        make(procedural)


def test_sample_stats_and_device_are_named():
    with pytest.raises(TypeError, match="^stats: "):
        sampling.sample(TEX, Sampler(), UV, stats="yes")
    with pytest.raises(ValueError, match="^device: "):
        sampling.sample(TEX, Sampler(), UV, device="gpu7")


@pytest.mark.parametrize("levels", [5, np.zeros((3, 4, 4)), "abc"])
def test_mip_levels_must_be_a_list_of_arrays(levels):
    with pytest.raises(TypeError, match="^mip_levels: "):
        Texture(np.zeros((8, 8)), mip_levels=levels)


@pytest.mark.parametrize("sampler", [Sampler(), Sampler(max_anisotropy=16.0), Sampler(min_filter="ewa"),
                                     Sampler(min_filter="sat")])  # fmt: skip
def test_derivatives_beyond_float32_in_texel_units_are_rejected(sampler):
    """|d|·size > FLT_MAX: the footprint filters saw inf − inf (NaN colours); rejected at the boundary."""
    tex = Texture(np.zeros((23, 37)))
    d = np.array([[1e37, 0.0]], np.float32)  # 1e37 · 37 texels > 3.4e38
    with pytest.raises(ValueError, match="^duv_dx: .*exceeds the float32 range"):
        sampling.sample(tex, sampler, [[0.5, 0.5]], d, np.zeros((1, 2), np.float32))
    ok = np.array([[3.4e38 / 37 * 0.99, 0.0]], np.float32)
    assert np.isfinite(sampling.sample(tex, sampler, [[0.5, 0.5]], ok, ok[:, ::-1].copy())).all()
    got = sampling.sample(tex, sampler, [[0.5, 0.5]], d, np.zeros((1, 2)), precision="float64")
    assert np.isfinite(got).all()


@pytest.mark.parametrize(
    "kwargs,match",
    [({"width": 0}, "^width: "), ({"height": 2.5}, "^height: "), ({"near_angle": 85, "far_angle": 80}, "^near_angle"),
     ({"far_angle": 90}, "^near_angle"), ({"tile": 0.0}, "^tile: "), ({"rotation": float("nan")}, "^rotation")],
)  # fmt: skip
def test_tilted_plane_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        sampling.TiltedPlane(**kwargs)


BAD_SIZES = [(0, "cube"), (-2, "sphere"), (2.5, "cube"), ((8, 0), "latlong"), ((8,), "latlong")]


@pytest.mark.parametrize("size,kind", BAD_SIZES)
def test_texel_solid_angles_sizes(size, kind):
    with pytest.raises(ValueError, match="^size: "):
        sampling.texel_solid_angles(size, kind)


def test_texel_solid_angles_still_sum_to_4pi():
    for size, kind in ((4, "cube"), (8, "latlong"), ((16, 8), "latlong"), (9, "sphere")):
        assert abs(sampling.texel_solid_angles(size, kind).sum() - 4 * np.pi) < 1e-9
