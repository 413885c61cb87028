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
