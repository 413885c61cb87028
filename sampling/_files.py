"""Writing files atomically: a temporary name in the same folder, then a rename into place.

A failure (or an interrupted run) leaves no file at the destination, never a partial one, and the
finished file gets the permissions an ordinary ``open(path, "w")`` would give it (mkstemp's are 0600).
Only regular files are ever replaced: a rename over a device node, a pipe or a socket would swap
the node itself for a regular file (as root, ``--out /dev/full`` would replace the device). A
symbolic link is written through: its target is replaced, the link stays.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable


def current_umask() -> int:
    """The process's umask (reading it means setting it: set back at once)."""
    umask = os.umask(0)
    os.umask(umask)
    return umask


_NOT_REGULAR = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISCHR, "a device file"),
    (stat.S_ISBLK, "a device file"),
    (stat.S_ISFIFO, "a named pipe"),
    (stat.S_ISSOCK, "a socket"),
)


def not_regular(path: str | os.PathLike) -> str | None:
    """What ``path`` is when it exists and is not a regular file ("a folder", "a device", ...), else None."""
    try:
        mode = os.stat(path).st_mode  # a link to a regular file is written through
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"not usable ({exc.strerror})"
    if stat.S_ISREG(mode):
        return None
    return next((what for is_kind, what in _NOT_REGULAR if is_kind(mode)), "not a regular file")


def _check_regular(path: str | os.PathLike) -> None:
    what = not_regular(path)
    if what is not None:
        raise ValueError(f"{os.fspath(path)!r} is {what}; texsim writes only regular files")


def check_writable_folder(folder: str | os.PathLike) -> None:
    """Fail unless a file can be created in ``folder`` (tried: permissions alone miss /proc, read-only mounts).

    Raises:
        ValueError: naming the folder and the reason.
    """
    folder = os.fspath(folder) or "."
    if not os.path.isdir(folder):
        raise ValueError(f"folder {folder!r} does not exist")
    try:
        fd, probe = tempfile.mkstemp(prefix=".texsim-probe.", dir=folder)
    except OSError as exc:
        raise ValueError(f"folder {folder!r} is not writable ({exc.strerror})") from None
    os.close(fd)
    os.unlink(probe)


def write_target(path: str | os.PathLike) -> str:
    """The file a write to ``path`` replaces: ``path``, or the file a symbolic link there points to.

    A link is written through (it stays a link, to the new content), as ``open(path, "w")`` would.
    """
    path = os.fspath(path)
    return os.path.realpath(path) if os.path.islink(path) else path


def check_output_file(path: str | os.PathLike) -> None:
    """Fail before any work unless ``path`` can be written as a regular file.

    Raises:
        ValueError: ``path`` exists and is not a regular file, or its folder is missing or not writable.
    """
    _check_regular(path)
    check_writable_folder(os.path.dirname(os.path.abspath(write_target(path))))


def atomic_write(path: str | os.PathLike, write: Callable[[str], None], suffix: str = "") -> None:
    """Call ``write(tmp_path)`` on a temporary file next to ``path``, then rename it to ``path``.

    Args:
        path: the destination (absent, or a regular file).
        write: writes the whole content to the path it is given.
        suffix: the temporary file's extension (some writers pick the format from it).

    Raises:
        ValueError: ``path`` exists and is not a regular file (nothing is written).
    """
    path = write_target(path)
    _check_regular(path)
    folder = os.path.dirname(os.path.abspath(path))
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=suffix, dir=folder)
        os.close(fd)
        write(tmp)
        os.chmod(tmp, 0o666 & ~current_umask())  # what open(path, "w") would give it
        os.replace(tmp, path)
        tmp = None
    finally:  # an exception, or an interrupt (KeyboardInterrupt, texsim's SIGTERM exception)
        if tmp is not None and os.path.lexists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""

    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    atomic_write(path, write)
