"""The command line against hostile files, processes and sizes: one line and exit 2, nothing left behind."""

import os
import stat

import numpy as np
import pytest

from sampling import cli
from sampling._files import atomic_write_text


def _one_error_line(capsys, *words):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("texsim: error: "), err
    for w in words:
        assert w in err[0], err
    return err[0]


def _device_copy(path):
    """A character device like /dev/full (as root), or None where mknod is not allowed."""
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 7))
    except (PermissionError, AttributeError):
        return None
    return path


def test_render_refuses_to_replace_a_device_file(tmp_path, capsys):
    dev = _device_copy(tmp_path / "full.png")
    if dev is None:
        pytest.skip("mknod needs root")
    assert cli.main(["render", "--scene", "plane", "--size", "8x6", "--out", str(dev)]) == 2
    _one_error_line(capsys, "--out", "device file")
    assert stat.S_ISCHR(os.stat(dev).st_mode) and os.listdir(tmp_path) == ["full.png"]


def test_compare_and_stress_refuse_a_device_out(tmp_path, capsys):
    dev = _device_copy(tmp_path / "full")
    if dev is None:
        pytest.skip("mknod needs root")
    assert cli.main(["compare", "--size", "8x6", "--out", str(dev)]) == 2
    _one_error_line(capsys, "--out", "not a folder")
    assert cli.main(["stress", "--group", "sizes", "--out", str(dev)]) == 2
    _one_error_line(capsys, "--out", "device file")
    assert stat.S_ISCHR(os.stat(dev).st_mode) and os.listdir(tmp_path) == ["full"]


def test_atomic_writes_never_replace_what_is_not_a_regular_file(tmp_path):
    os.mkfifo(tmp_path / "pipe")
    with pytest.raises(ValueError, match="named pipe"):
        atomic_write_text(tmp_path / "pipe", "text")
    assert stat.S_ISFIFO(os.stat(tmp_path / "pipe").st_mode) and os.listdir(tmp_path) == ["pipe"]


@pytest.mark.parametrize("out", ["FOLDER", "/proc/x.md", "MISSING/x.md"])
def test_stress_checks_its_out_before_running_the_suite(tmp_path, capsys, monkeypatch, out):
    from sampling import stress

    def never(**kwargs):
        raise AssertionError("the suite ran before --out was checked")

    monkeypatch.setattr(stress, "run_suite", never)
    out = out.replace("FOLDER", str(tmp_path)).replace("MISSING", str(tmp_path / "missing"))
    assert cli.main(["stress", "--out", out]) == 2
    _one_error_line(capsys, "--out")


def test_render_out_in_proc_is_refused_up_front(capsys):
    assert cli.main(["render", "--scene", "plane", "--size", "8x6", "--out", "/proc/x.png"]) == 2
    _one_error_line(capsys, "--out", "/proc")


# ---- hostile scene documents, sizes, disks and streams: one line, exit 2, nothing written ----

import copy  # noqa: E402
import errno  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from importlib import resources  # noqa: E402

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

PLANE = json.loads(resources.files("sampling.scene").joinpath("data", "plane.json").read_text())


def _scene_file(tmp_path, text: str, name: str = "s.json") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _edited(change) -> str:
    data = copy.deepcopy(PLANE)
    change(data)
    return json.dumps(data)


def _corrupt_env(tmp_path, suffix: str) -> str:
    (tmp_path / f"bad{suffix}").write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 4\n\x01\x02")
    return _edited(lambda d: d.update(environment={"source": f"bad{suffix}"}))


SCENES = {
    "deep_nesting": (lambda t: "[" * 100_000 + "]" * 100_000, "nested deeper"),
    "5000_digits": (lambda t: json.dumps(PLANE).replace('"checks": 8', '"checks": ' + "9" * 5000), "4300 digits"),
    "checks_2.5": (lambda t: _edited(lambda d: d["textures"]["checker"]["params"].update(checks=2.5)),
                   "textures.checker.params.checks"),
    "radius_1e20": (lambda t: _edited(lambda d: d["primitives"].append(
        {"kind": "sphere", "center": [0, 1, -5], "radius": 1e20, "material": "checker"})), "primitives[2].radius"),
    "uv_scale_1e39": (lambda t: _edited(lambda d: d["primitives"][0]["uv"].update(scale=[1e39, 1])),
                      "primitives[0].uv.scale[0]"),
    "int_10^400": (lambda t: _edited(lambda d: d["background"].update(color=[10**400, 0, 0])), "background.color"),
    "corrupt_hdr": (lambda t: _corrupt_env(t, ".hdr"), "environment.source"),
    "corrupt_exr": (lambda t: _corrupt_env(t, ".exr"), "environment.source"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(SCENES))
def test_hostile_scene_documents_get_one_line(tmp_path, capsys, case):
    make, words = SCENES[case]
    scene = _scene_file(tmp_path, make(tmp_path))
    out = tmp_path / "out"
    out.mkdir()
    assert cli.main(["render", "--scene", scene, "--size", "8x6", "--out", str(out / "x.png")]) == 2
    _one_error_line(capsys, "--scene", words)
    assert os.listdir(out) == []


@pytest.mark.parametrize("extra", [[], ["--filter", "sat"]])
def test_a_profile_that_cannot_run_the_filter_is_named(tmp_path, capsys, extra):
    scene = _scene_file(tmp_path, _edited(lambda d: d["materials"]["checker"].update(
        sampler={"profile": "hw8", **({} if extra else {"min_filter": "ewa"})})))  # fmt: skip
    assert cli.main(["render", "--scene", scene, "--size", "8x6", "--out", str(tmp_path / "x.png"), *extra]) == 2
    line = _one_error_line(capsys, "'hw8'")
    assert "custom" not in line and not (tmp_path / "x.png").exists()


HOSTILE = st.one_of(
    st.integers(min_value=-(10**500), max_value=10**500), st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e39, -1e39, 1e20, 2.5, 0, -1, None, True, "", "x", [], {}, [[[]]], [1e39] * 3]),
    st.text(max_size=5), st.lists(st.floats(), max_size=4),
)  # fmt: skip


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            yield from _leaves(v, (*path, k))
    yield path


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(where=st.sampled_from([p for p in _leaves(PLANE) if p]), value=HOSTILE)
def test_any_hostile_value_anywhere_in_a_scene_is_rendered_or_one_line(tmp_path, capsys, where, value):
    def change(d):
        node = d
        for k in where[:-1]:
            node = node[k]
        node[where[-1]] = value

    edited = json.loads(_edited(change))
    scene = _scene_file(tmp_path, json.dumps(edited))
    out = tmp_path / "x.npy"
    code = cli.main(["render", "--scene", scene, "--size", "8x6", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    if code == 0:
        # What renders is a picture: finite, and between the darkest and brightest thing the scene
        # can show (its textures are procedural, in [0, 1], and unlit; the background is its colour).
        image = np.load(out)
        out.unlink()
        bg = edited.get("background", {}).get("color") if isinstance(edited.get("background"), dict) else None
        bg = [float(c) for c in bg] if isinstance(bg, list) and all(isinstance(c, (int, float)) for c in bg) else []
        lo, hi = min([0.0, *bg]), max([1.0, *bg])
        assert image.shape == (6, 8, 3) and np.isfinite(image).all(), (where, value)
        assert lo - 1e-6 <= image.min() and image.max() <= hi + 1e-6, (where, value, image.min(), image.max())
    else:
        assert code == 2 and len(err) == 1 and err[0].startswith("texsim: error: "), (where, value, err)
        assert not out.exists()


@settings(deadline=None, derandomize=True)
@given(st.one_of(st.integers(min_value=-5, max_value=10**30).map(str), st.text(max_size=8)),
       st.integers(min_value=0, max_value=10**30).map(str))  # fmt: skip
def test_any_size_text_is_a_bounded_size_or_a_usage_error(w, h):
    from sampling.commands.render import MAX_SIDE, parse_size

    try:
        size = parse_size(f"{w}x{h}")
    except cli.UsageError as exc:
        assert str(exc).startswith("--size")
    else:
        assert all(1 <= s <= MAX_SIDE for s in size)


def test_a_size_too_large_for_any_image_is_one_line(capsys):
    assert cli.main(["render", "--scene", "plane", "--size", "99999999999999999999x1"]) == 2
    _one_error_line(capsys, "--size")
    assert cli.main(["compare", "--size", "70000x1"]) == 2
    _one_error_line(capsys, "--size", "65536")


def _disk_full(path, *args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device", str(path))


def test_a_full_disk_during_render_is_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    import imageio.v3 as iio

    monkeypatch.setattr(iio, "imwrite", _disk_full)
    assert cli.main(["render", "--scene", "plane", "--size", "8x6", "--out", str(tmp_path / "x.png")]) == 2
    _one_error_line(capsys, "No space left on device", "nothing was replaced")
    assert os.listdir(tmp_path) == []


def test_a_full_disk_during_compare_keeps_the_old_report(tmp_path, capsys, monkeypatch):
    from sampling.report import images

    out = tmp_path / "rep"
    (out / "images").mkdir(parents=True)
    (out / "results.json").write_text("old")
    real, calls = images.write_png, []

    def fills_up(path, rgb8, *args, **kwargs):
        calls.append(path)
        if len(calls) > 3:  # a few images fit, then the disk is full
            _disk_full(path)
        real(path, rgb8, *args, **kwargs)

    monkeypatch.setattr(images, "write_png", fills_up)
    argv = ["compare", "--scene", "plane", "--size", "16x12", "--filters", "nearest", "--repeats", "1",
            "--truth-strata", "16", "--out", str(out)]  # fmt: skip
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    last = err.replace("\r", "\n").strip().splitlines()[-1]  # after the progress bar
    assert "Traceback" not in err and last.startswith("texsim: error: writing ") and "No space left" in last, err
    assert (out / "results.json").read_text() == "old" and os.listdir(out / "images") == []
    assert sorted(os.listdir(tmp_path)) == ["rep"]


def test_stdout_to_a_full_device_is_one_line():
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    with open("/dev/full", "w") as full:
        got = subprocess.run([sys.executable, "-m", "sampling.cli", "info"], stdout=full, stderr=subprocess.PIPE,
                             text=True)  # fmt: skip
    assert got.returncode == 2
    assert got.stderr.strip().splitlines() == ["texsim: error: writing to stdout: No space left on device"]


NUMBER = st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(["inf", "n/a"]))


@settings(deadline=None, derandomize=True)
@given(st.lists(st.fixed_dictionaries({k: NUMBER for k in (
    "time_s", "time_s_q1", "time_s_q3", "texels_per_pixel", "rmse", "psnr", "ssim", "flip")}), max_size=3))
def test_the_results_table_prints_any_numbers(rows):
    import contextlib
    import io

    from sampling.commands.compare import print_table

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        print_table({"results": [{"name": f"f{k}", **r} for k, r in enumerate(rows)]})
    assert len(buf.getvalue().splitlines()) == 1 + len(rows)


# ---- memory: estimated before anything is allocated ----


def _png_header_only(path, width: int, height: int) -> None:
    """A PNG whose header says width x height RGBA (8-bit), with no pixel data: enough to read its size."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b""))


@pytest.mark.parametrize(
    "argv,words",
    [
        (["render", "--scene", "plane", "--size", "20000x20000"], ["render --size 20000x20000", "62.6 GiB"]),
        (["compare", "--scene", "plane", "--size", "30000x30000"], ["compare --size 30000x30000", "TiB"]),
        (["render", "--scene", "SIZE100K"], ["textures.checker.size", "100000x100000", "GiB"]),
        (["render", "--scene", "BIGPNG"], ["textures.checker.path", "16384x16384", "5.33 GiB"]),
        (["compare", "--scene", "plane", "--size", "16x12", "--texture", "PNG"], ["--texture", "5.33 GiB"]),
    ],
)
def test_work_too_large_for_the_memory_is_refused_up_front(tmp_path, capsys, monkeypatch, argv, words):
    monkeypatch.setenv("TEXSIM_MEMORY_AVAILABLE", str(4 * 2**30))
    png = tmp_path / "big.png"
    _png_header_only(png, 16384, 16384)
    texture = {"path": str(png)}
    scenes = {
        "SIZE100K": _edited(lambda d: d["textures"]["checker"].update(size=100000)),
        "BIGPNG": _edited(lambda d: d["textures"].update(checker=texture)),
    }
    argv = [_scene_file(tmp_path, scenes[a]) if a in scenes else str(png) if a == "PNG" else a for a in argv]
    out = tmp_path / "out"
    out.mkdir()
    target = str(out / ("x.png" if argv[0] == "render" else "rep"))
    assert cli.main([*argv, "--out", target]) == 2
    _one_error_line(capsys, *words, "4 GiB is available")
    assert os.listdir(out) == []


def test_the_estimates_count_what_the_issue_counts():
    from sampling import _memory

    assert _memory.texture_bytes(16384, 16384) == 16384**2 * 16 * 4 // 3
    assert _memory.TRUTH_BYTES_PER_PIXEL >= 9 * 14 * 8
    per_filter = _memory.compare_bytes(640, 400, 27) - _memory.compare_bytes(640, 400, 26)
    assert per_filter == 640 * 400 * _memory.COMPARE_BYTES_PER_PIXEL_PER_FILTER


def test_memory_sizes_of_any_magnitude_are_written_out():
    from sampling import _memory

    assert _memory.size_text(1536 * 1024**3) == "1.5 TiB"
    assert _memory.size_text(10**400) == "more than 1e15 PiB"  # integer sizes beyond any float


GLTF = json.loads(resources.files("sampling.scene").joinpath("data", "mesh.gltf").read_text())


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(where=st.sampled_from([p for p in _leaves(GLTF) if p]), value=HOSTILE)
def test_any_hostile_value_anywhere_in_a_gltf_is_rendered_or_one_line(tmp_path, capsys, where, value):
    data = copy.deepcopy(GLTF)
    node = data
    for k in where[:-1]:
        node = node[k]
    node[where[-1]] = value
    scene = _scene_file(tmp_path, json.dumps(data), "m.gltf")
    out = tmp_path / "x.png"
    code = cli.main(["render", "--scene", scene, "--size", "8x6", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    if code == 0:
        out.unlink()
    else:
        assert code == 2 and len(err) == 1 and err[0].startswith("texsim: error: --scene: "), (where, value, err)
        assert not out.exists()
