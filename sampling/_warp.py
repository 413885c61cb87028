"""Warp initialisation shared by every entry point."""

from __future__ import annotations

import os
import re
import sys
import tempfile

from sampling._warp_builds import SHARED_FOLDER, share_cpu_builds

# Warp's native library prints this (C stdio, straight to file descriptor 2) from wp.init() on
# every machine without libcuda, whether or not a CUDA device is ever used.
_CUDA_DRIVER_NOTICE = re.compile(r"^Warp CUDA (warning|error).*(CUDA driver|libcuda)", re.IGNORECASE)
_initialised = False
# Replaces Warp's CPU compiler flags (wp.config.cpu_compiler_flags) for every kernel texsim builds,
# when set and not empty. Warp's own raise LLVM's inlining thresholds: lookups run up to 2x faster,
# and each kernel takes 2-3x as long to compile. The flags are part of Warp's cache key.
CPU_FLAGS_VARIABLE = "TEXSIM_WARP_CPU_FLAGS"


def wants_cuda(device: object) -> bool:
    """True when ``device`` names a CUDA device (``"cuda"``, ``"cuda:0"``, a Warp CUDA device)."""
    if device is None:
        return False
    return str(getattr(device, "alias", device)).strip().lower().startswith("cuda")


def init_warp(device: object = None) -> None:
    """Initialise Warp once, with only warnings logged (no banner on every call).

    Args:
        device: the device the caller is about to use. Unless it is a CUDA device, Warp's notice
            that no CUDA driver could be loaded is dropped: on a CPU-only machine it says nothing
            the user asked about. Every other line Warp prints at initialisation is kept.
    """
    global _initialised
    if _initialised:
        return
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING
    flags = os.environ.get(CPU_FLAGS_VARIABLE, "").strip()
    if flags:
        wp.config.cpu_compiler_flags = flags
    if wants_cuda(device):
        wp.init()
    else:
        _init_without_driver_notice(wp)
    share_cpu_builds()
    _initialised = True


def _init_without_driver_notice(wp) -> None:
    """``wp.init()`` with file descriptor 2 captured, and its output written back minus the notice."""
    try:
        saved = os.dup(2)
    except OSError:  # no stderr descriptor at all: nothing to filter
        wp.init()
        return
    sys.stderr.flush()
    with tempfile.TemporaryFile() as captured:
        os.dup2(captured.fileno(), 2)
        try:
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        captured.seek(0)
        text = captured.read().decode("utf-8", errors="replace")
    kept = [line for line in text.splitlines() if not _CUDA_DRIVER_NOTICE.search(line)]
    if kept:
        sys.stderr.write("\n".join(kept) + "\n")


def cached_modules() -> int:
    """How many compiled modules Warp's kernel cache holds (0 for an empty or missing cache)."""
    import warp as wp

    init_warp()
    try:
        return sum(
            1 for entry in os.scandir(wp.config.kernel_cache_dir) if entry.is_dir() and entry.name != SHARED_FOLDER
        )
    except (OSError, TypeError):
        return 0
