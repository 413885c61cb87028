"""The texsim command line: --help, info, and one-line errors with exit code 2."""

import subprocess
import sys

import numpy as np
import pytest

from sampling.cli import main


def test_help_lists_subcommands(capsys):
    assert main([]) == 0
    assert "info" in capsys.readouterr().out


def test_info_prints_versions(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("texsim ") and "warp " in out and "device cpu" in out


def test_unknown_subcommand_is_one_line_exit_2(capsys):
    assert main(["frobnicate"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("texsim: error:")


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "sampling.cli", "--help"], capture_output=True, text=True, check=True)
    assert "texsim" in out.stdout


@pytest.mark.parametrize("text,size", [("640x400", (640, 400)), ("640X480", (640, 480)), (" 32 x 24 ", (32, 24))])
def test_size_accepts_a_capital_x_on_purpose(text, size):
    from sampling.commands import compare, render

    assert compare.parse_size(text) == size
    assert render.parse_size(text) == size


@pytest.mark.parametrize("text", ["640", "640x", "0x10", "640*480", "-4x4"])
def test_size_rejects_anything_else_naming_the_option(text):
    from sampling.cli import UsageError
    from sampling.commands import compare

    with pytest.raises(UsageError, match="--size"):
        compare.parse_size(text)


def test_help_says_the_size_may_use_a_capital_x(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "may be written X" in out and "default 640x400" in out


def test_render_without_out_says_where_it_wrote(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["render", "--scene", "plane", "--size", "8X6"]) == 0
    out = capsys.readouterr().out
    written = tmp_path / "render.png"
    assert written.is_file()
    assert str(written.resolve()) in out and "no --out given" in out


def test_render_with_out_prints_the_full_path(tmp_path, capsys):
    target = tmp_path / "img.npy"
    assert main(["render", "--scene", "plane", "--size", "8x6", "--out", str(target)]) == 0
    out = capsys.readouterr().out
    assert str(target.resolve()) in out and "no --out given" not in out


def test_no_cuda_driver_notice_unless_cuda_is_asked_for():
    code = "from sampling._warp import init_warp; init_warp('cpu'); import warp; print(len(warp.get_devices()))"
    got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "CUDA driver" not in got.stderr and "libcuda" not in got.stderr, got.stderr
    assert int(got.stdout) >= 1


def _srgb8_reference(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1's encoding in float64, unquantised: what an 8-bit sRGB file rounds (×255)."""
    c = np.clip(np.asarray(linear, np.float64), 0.0, 1.0)
    return 255.0 * np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


@pytest.mark.parametrize("ext", [".png", ".exr", ".npy"])
def test_render_files_hold_the_rendered_image(tmp_path, monkeypatch, ext):
    """The file's values, not only its shape: 8-bit sRGB within half a step, float files bit for bit."""
    import sampling.scene

    seen = []
    real_write = sampling.scene.write_image
    monkeypatch.setattr(sampling.scene, "write_image",
                        lambda path, image: seen.append(image) or real_write(path, image))  # fmt: skip
    target = tmp_path / f"img{ext}"
    assert main(["render", "--scene", "plane", "--size", "24x16", "--out", str(target)]) == 0
    (image,) = seen
    image = np.asarray(image, np.float32)
    assert image.shape == (16, 24, 3) and np.ptp(image) > 0.1  # a picture, not a flat field
    if ext == ".png":
        import imageio.v3 as iio

        data = iio.imread(target)
        assert data.dtype == np.uint8 and data.shape == image.shape
        assert np.abs(data - _srgb8_reference(image)).max() <= 0.5 + 1e-6
    elif ext == ".npy":
        data = np.load(target)
        assert data.dtype == np.float32
        np.testing.assert_array_equal(data, image)
    else:
        import OpenEXR

        with OpenEXR.File(str(target)) as f:
            data = np.asarray(f.channels()["RGB"].pixels)
        assert data.dtype == np.float32
        np.testing.assert_array_equal(data, image)
