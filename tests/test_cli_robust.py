"""The command line against hostile files, processes and sizes: one line and exit 2, nothing left behind."""

import os
import stat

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
