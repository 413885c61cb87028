"""Warp initialisation shared by every entry point."""

from __future__ import annotations

import functools


@functools.cache
def init_warp() -> None:
    """Initialise Warp once, with only warnings logged (no banner on every call)."""
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING
    wp.init()
