"""Texture construction: dtypes, colour spaces, files, and bad input."""

import numpy as np
import pytest

from sampling import Texture
from sampling.texture import linear_to_srgb, srgb_to_linear


def test_dtypes_are_normalised():
    assert Texture(np.array([[255, 0]], np.uint8), color_space="linear").data[0, :, 0].tolist() == [1.0, 0.0]
    np.testing.assert_allclose(Texture(np.array([[65535, 32768]], np.uint16)).data[0, :, 0], [1.0, 32768 / 65535])
    for dt in (np.float16, np.float32, np.float64):
        np.testing.assert_allclose(Texture(np.array([[0.5, 2.0]], dt)).data[0, :, 0], [0.5, 2.0])


def test_srgb_decodes_colour_but_not_alpha():
    px = np.array([[[128, 128, 128, 128]]], np.uint8)
    t = Texture(px)  # uint8 defaults to sRGB
    want = ((128 / 255 + 0.055) / 1.055) ** 2.4
    np.testing.assert_allclose(t.data[0, 0], [want, want, want, 128 / 255], rtol=1e-6)
    assert Texture(px, color_space="linear").data[0, 0, 0] == np.float32(128 / 255)
    c = np.linspace(0, 1, 101)
    np.testing.assert_allclose(linear_to_srgb(srgb_to_linear(c)), c, atol=1e-12)
    # the two branches of the sRGB curve meet (continuity at the 0.04045 threshold)
    assert abs(srgb_to_linear(0.04045) - 0.04045 / 12.92) < 1e-9


def test_shapes_and_channels():
    assert Texture(np.zeros((3, 5))).channels == 1
    t = Texture(np.zeros((3, 5, 4)))
    assert (t.width, t.height, t.channels) == (5, 3, 4)


@pytest.mark.parametrize(
    "data,exc,match",
    [
        (np.zeros((0, 4)), ValueError, "empty"),
        (np.zeros((4, 4, 5)), ValueError, "C in 1..4"),
        (np.zeros((2, 2, 2, 2)), ValueError, "shape"),
        (np.zeros((4, 4), np.int32), TypeError, "dtype"),
        (np.array([[np.nan, 1.0]]), ValueError, "non-finite"),
        (np.array([[np.inf, 1.0]]), ValueError, "non-finite"),
        ([[1.0, 2.0]], TypeError, "NumPy array"),
    ],
)
def test_bad_data_is_rejected_with_the_argument_named(data, exc, match):
    with pytest.raises(exc, match=match) as info:
        Texture(data)
    assert str(info.value).startswith("data")


def test_bad_color_space():
    with pytest.raises(ValueError, match="color_space"):
        Texture(np.zeros((2, 2)), color_space="xyz")


def test_from_file_roundtrip_and_errors(tmp_path):
    import imageio.v3 as iio

    img = (np.random.default_rng(0).random((6, 9, 3)) * 255).astype(np.uint8)
    path = tmp_path / "img.png"
    iio.imwrite(path, img)
    t = Texture.from_file(path)
    np.testing.assert_allclose(t.data, srgb_to_linear(img / 255.0), atol=1e-6)
    assert t.name == "img.png"
    with pytest.raises(FileNotFoundError, match="nope.png"):
        Texture.from_file(tmp_path / "nope.png")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image at all")
    with pytest.raises(ValueError, match="bad.png"):
        Texture.from_file(bad)
