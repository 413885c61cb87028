"""Warp's CPU builds, shared between the threads and processes that would otherwise repeat them.

Two costs of a cold kernel cache are repeats, not work:

- Warp builds clang's precompiled header of its ``builtin.h`` into a temporary folder of each
  *thread* (about 5 s of a core). A cold ``texsim compare`` compiles on several threads in several
  processes (its compile threads, the kernel warmer's), and the test suite on fifteen; each built
  the same header again. Here every build with the same compiler options uses one folder in the
  kernel cache, and the first build there makes the header while the others wait for it.
- Two processes that need one new module at once both compile it (Warp renames a finished build
  into the cache, so the second copy is thrown away). Here a build waits for another process's
  build of the same module and takes its object file.

Both are file locks (``fcntl.flock``) in ``<kernel cache>/texsim-builds``, so a crashed process
holds nothing. The object code is clang's either way: the header is the same header, built with
the same options, and the object taken is the one the same source and options gave.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import inspect
import os
import re
import shutil
from collections.abc import Callable, Iterator

SHARED_FOLDER = "texsim-builds"
"""The folder in Warp's kernel cache that holds the shared headers and the build locks (not a module)."""
READY = ".ready"
"""Written beside a precompiled header once it is whole: builds that find it use the header without waiting."""
_THREAD_SUFFIX = re.compile(r"_p\d+_t\d+$")  # Warp builds module M in M_p<pid>_t<thread>, then renames it to M


def share_cpu_builds() -> bool:
    """Route Warp's CPU builds through :func:`shared_build` (once per process); False where Warp's build differs."""
    try:
        import fcntl  # noqa: F401 - POSIX file locks
    except ImportError:  # pragma: no cover - Windows
        return False
    import warp as wp
    import warp._src.build as build

    original = getattr(build, "build_cpu", None)
    if original is None or getattr(original, "shares_builds", False):
        return original is not None
    try:
        signature = inspect.signature(original)
    except (TypeError, ValueError):
        return False
    if not {"pch_dir", "use_precompiled_headers"} <= set(signature.parameters):
        return False
    headers = os.path.join(getattr(build, "warp_home", ""), "native", "builtin.h")
    build.build_cpu = shared_build(original, lambda: os.path.join(wp.config.kernel_cache_dir, SHARED_FOLDER), headers)
    return True


def shared_build(original: Callable, root: Callable[[], str], headers: str) -> Callable:
    """``original`` (Warp's ``build_cpu``) with a shared precompiled header and one build per module.

    Args:
        original: the build function, called as Warp calls it: ``(obj_path, cpp_path, **options)``.
        root: the shared folder (read on every build, since the kernel cache folder may change).
        headers: a file whose size and modification time key the header (Warp's ``builtin.h``): a
            reinstalled Warp gets a header of its own instead of one clang would refuse as stale.
    """
    signature = inspect.signature(original)

    @functools.wraps(original)
    def build_cpu(*args, **kwargs):
        bound = signature.bind(*args, **kwargs)
        bound.apply_defaults()
        options = bound.arguments
        folder = root()
        obj_path = str(options["obj_path"])
        module = _THREAD_SUFFIX.sub("", os.path.basename(os.path.dirname(obj_path)))
        locks = os.path.join(folder, "locks")
        # Warp renames the build into the cache after this returns: the object is also kept (a hard
        # link) beside the lock, so a build that waited finds it whether or not the rename happened.
        kept = os.path.join(locks, f"{module}.{os.path.basename(obj_path)}")
        with _locked(os.path.join(locks, module + ".lock")):
            if os.path.isfile(kept):  # another thread or process built it while this one waited
                shutil.copyfile(kept, obj_path)
                return None
            result = _build(original, bound, folder, headers)
            with contextlib.suppress(OSError):
                os.link(obj_path, kept)
            return result

    build_cpu.shares_builds = True
    return build_cpu


def _build(original: Callable, bound: inspect.BoundArguments, folder: str, headers: str):
    """``original`` on ``bound``, with the shared header folder of its options (made by the first build there)."""
    options = bound.arguments
    if not options["use_precompiled_headers"]:
        return original(*bound.args, **bound.kwargs)
    options["pch_dir"] = pch = os.path.join(folder, "pch-" + _header_key(options, headers))
    os.makedirs(pch, exist_ok=True)
    if not os.path.exists(os.path.join(pch, READY)):
        with _locked(os.path.join(pch, ".lock")):
            if not os.path.exists(os.path.join(pch, READY)):  # the first build makes the header
                result = original(*bound.args, **bound.kwargs)
                if any(name.endswith(".pch") for name in os.listdir(pch)):
                    open(os.path.join(pch, READY), "w").close()
                return result
    return original(*bound.args, **bound.kwargs)


def _header_key(options: dict, headers: str) -> str:
    """What the precompiled header depends on: the compiler options and the header files' version."""
    try:
        stat = os.stat(headers)
        version = (stat.st_size, stat.st_mtime_ns)
    except OSError:
        version = None
    keyed = {k: v for k, v in options.items() if k not in ("obj_path", "cpp_path", "pch_dir", "verbose")}
    return hashlib.sha256(repr((sorted(keyed.items()), headers, version)).encode()).hexdigest()[:16]


@contextlib.contextmanager
def _locked(path: str) -> Iterator[None]:
    """An exclusive ``flock`` on ``path`` (made if missing); no lock where the file system has none."""
    import fcntl

    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "a") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX)
        except OSError:  # a file system without locks: build as Warp would
            pass
        yield
