"""What a test does when this machine lacks a real driver or browser it needs.

Under ``CI=true`` (``.ci/run`` sets it) a missing Mesa, moderngl or Chromium is a failure with a
one-line reason: CI installs them, so their absence is a broken set-up, never a pass. Elsewhere the
test skips, and ``-ra`` (pyproject's addopts) prints the reason in pytest's summary.
"""

import os

import pytest


def in_ci() -> bool:
    """Whether this run is CI's (the ``CI`` variable, as CI services set it)."""
    return os.environ.get("CI", "").strip().lower() in ("1", "true", "yes")


def unavailable(reason: str) -> None:
    """Fail (under CI) or skip (elsewhere) the running test with ``reason``, reduced to one line."""
    line = " ".join(reason.split())
    if len(line) > 300:
        line = line[:297] + "..."
    if in_ci():
        pytest.fail(f"CI=true and {line}", pytrace=False)
    pytest.skip(line)
