"""An output folder written whole or not at all: a lock, a staging folder beside it, a swap at the end.

Two runs writing into one folder would mix their files, and an interrupted run would leave the
old report's pages beside the new run's images. :class:`StagedFolder` holds a lock beside the
folder for the whole run (so a second run is refused before it does any work), has the report
written into a fresh staging folder next to it (same file system, so renames are atomic), and
only at the end swaps the staging folder in: one ``renameat2(RENAME_EXCHANGE)`` where the kernel
has it, else two renames (the old folder is away for a moment, never mixed). The old folder is
removed after the swap; on any failure or interrupt the staging folder is removed instead and the
old folder is left as it was.

The lock is ``.NAME.lock`` beside the folder: an ``flock`` (released by the kernel when its holder
dies, however it dies) on a file holding the holder's pid, for the message. A lock file whose
holder has died is simply taken over, and the staging folders such a run left are removed.
"""

from __future__ import annotations

import ctypes
import fcntl
import os
import shutil
import tempfile

from sampling._files import current_umask

REPORT_ENTRIES = frozenset(
    {"index.html", "results.json", "images", "time_vs_error.svg", "time_vs_error_gaussian.svg", "traffic_vs_error.svg",
     "time_vs_error.png", "time_vs_error_gaussian.png", "traffic_vs_error.png"}
)  # fmt: skip
"""What a ``texsim compare`` folder holds (the plots were PNGs in older reports); a folder holding anything else
is not replaced."""

_RENAME_EXCHANGE = 2


def remove_tree(path: str, threads: int = 8) -> None:
    """``shutil.rmtree(path, ignore_errors=True)``, each folder's files unlinked on ``threads`` threads.

    On a journalling file system the unlink of a file already written back to disk waits on the
    disk (about 3 ms each on the development machine), and a report holds a few hundred files: one
    at a time that is half a second, in parallel a fraction of it. The folders are walked by file
    descriptor (``os.fwalk``), so a link inside is removed, never followed.
    """
    from concurrent.futures import ThreadPoolExecutor

    def unlink(name: str, folder: int) -> None:
        try:
            os.unlink(name, dir_fd=folder)
        except OSError:
            pass  # what is left, rmtree below removes or leaves, as it would have

    try:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            for _, _, files, folder in os.fwalk(path):
                list(pool.map(unlink, files, [folder] * len(files)))  # done before fwalk closes the folder
    except OSError:
        pass
    shutil.rmtree(path, ignore_errors=True)


class FolderBusyError(Exception):
    """The folder is held by another live run (or cannot be used); the message is one line."""


def _exchange(a: str, b: str) -> bool:
    """Swap two paths atomically (Linux renameat2); False where the system or file system lacks it."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    return renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE) == 0


class StagedFolder:
    """Lock ``path`` for this process and give a staging folder to write the new content into.

    Use as a context manager (or :meth:`acquire` and :meth:`release`): entering takes the lock
    (raising :class:`FolderBusyError` when another run holds it, or when ``path`` holds files that
    are not a report's); :meth:`staging` creates the staging folder; :meth:`commit` swaps it in;
    leaving removes what was not committed and releases the lock.

    Args:
        path: the output folder (need not exist).
        allowed: the entries an existing folder may hold to be replaced.
    """

    def __init__(self, path: str | os.PathLike, allowed: frozenset[str] = REPORT_ENTRIES):
        # A link is written through: the report replaces the link's target and the link stays (swapping
        # the link itself would leave the target holding the old report).
        self.path = os.path.realpath(os.fspath(path))
        self.parent, self.name = os.path.split(self.path)
        self.allowed = allowed
        self.lock_path = os.path.join(self.parent, f".{self.name}.lock")
        self._lock_fd: int | None = None
        self._staging: str | None = None

    def __enter__(self) -> StagedFolder:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def acquire(self) -> None:
        """Take the lock (see the class); raises :class:`FolderBusyError`."""
        self._check_replaceable()
        os.makedirs(self.parent, exist_ok=True)
        self._lock()
        try:
            self._remove_leftovers()
        except BaseException:
            self._unlock()
            raise

    def release(self) -> None:
        """Remove the staging folder if it was not committed, and release the lock."""
        try:
            if self._staging is not None:
                shutil.rmtree(self._staging, ignore_errors=True)
                self._staging = None
        finally:
            self._unlock()

    def staging(self) -> str:
        """A new empty folder beside ``path`` to write the whole content into."""
        if self._staging is None:
            self._staging = tempfile.mkdtemp(prefix=f".{self.name}.staging-", dir=self.parent)
            os.chmod(self._staging, 0o777 & ~current_umask())
        return self._staging

    def commit(self) -> None:
        """Put the staging folder in place of ``path``; the old folder is removed after the swap."""
        staged, self._staging = self._staging, None
        if staged is None:
            raise RuntimeError("commit() before staging()")
        try:
            if not os.path.lexists(self.path):
                os.rename(staged, self.path)
                return
            if _exchange(staged, self.path):
                old = staged  # the exchange left the old folder at the staging name
            else:
                old = tempfile.mkdtemp(prefix=f".{self.name}.old-", dir=self.parent)
                os.rename(self.path, os.path.join(old, "report"))
                os.rename(staged, self.path)
            remove_tree(old)
        except BaseException:
            if os.path.isdir(staged) and os.path.lexists(self.path):
                shutil.rmtree(staged, ignore_errors=True)
            raise

    def _check_replaceable(self) -> None:
        if not os.path.isdir(self.path):
            return
        extra = sorted(set(os.listdir(self.path)) - self.allowed)
        if extra:
            shown = ", ".join(repr(e) for e in extra[:3]) + (", ..." if len(extra) > 3 else "")
            raise FolderBusyError(
                f"{self.path!r} holds files that are not part of a texsim report ({shown}); the report replaces "
                "the whole folder, so give a new or empty folder (or a previous report's)"
            )

    def _lock(self) -> None:
        while True:
            fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.read(fd, 64).decode("ascii", "replace").strip() or "unknown"
                os.close(fd)
                raise FolderBusyError(
                    f"{self.path!r} is being written by another texsim run (pid {holder}; lock {self.lock_path}); "
                    "wait for it or choose another --out"
                ) from None
            except BaseException:
                os.close(fd)
                raise
            # The holder before us may have removed the file between our open and our flock: then
            # we hold a lock on a file no one else can see, and must lock the new one.
            try:
                same = os.stat(self.lock_path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            self._lock_fd = fd
            return

    def _unlock(self) -> None:
        if self._lock_fd is None:
            return
        try:
            os.unlink(self.lock_path)
        except FileNotFoundError:
            pass
        finally:
            os.close(self._lock_fd)
            self._lock_fd = None

    def _remove_leftovers(self) -> None:
        """Staging and old folders of runs that died (we hold the lock: no live run owns them)."""
        for entry in os.listdir(self.parent):
            if entry.startswith((f".{self.name}.staging-", f".{self.name}.old-")):
                shutil.rmtree(os.path.join(self.parent, entry), ignore_errors=True)
