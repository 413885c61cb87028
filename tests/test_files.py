"""Atomic file writes: all or nothing, with ordinary permissions."""

import os
import stat

import pytest

from sampling._files import atomic_write, atomic_write_text


def test_atomic_write_gives_ordinary_permissions(tmp_path):
    target = tmp_path / "out.txt"
    atomic_write_text(target, "hello")
    assert target.read_text() == "hello"
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask
    assert os.listdir(tmp_path) == ["out.txt"]


def test_a_failed_write_leaves_nothing(tmp_path):
    def boom(tmp):
        with open(tmp, "w") as fh:
            fh.write("half")
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        atomic_write(tmp_path / "out.png", boom, suffix=".png")
    assert os.listdir(tmp_path) == []
