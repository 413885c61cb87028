"""Benchmarks: the files are named ``bench_*.py`` (not tests), so collect them here.

``pytest bench --benchmark-only`` runs every benchmark; ``pytest bench --benchmark-disable`` runs each
one once, untimed (the CI smoke run that catches a broken benchmark).
"""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

from sampling._warp import init_warp  # noqa: E402

init_warp()


def pytest_collect_file(file_path, parent):
    """Collect ``bench_*.py`` as test modules (pytest's default pattern is ``test_*.py``)."""
    # A file named on the command line is collected by pytest itself already.
    if file_path.suffix == ".py" and file_path.name.startswith("bench_") and not parent.session.isinitpath(file_path):
        return pytest.Module.from_parent(parent, path=file_path)
    return None


def pytest_xdist_auto_num_workers(config) -> int:
    """No xdist workers for benchmarks: pyproject's ``-n auto`` is for the tests.

    A benchmark times one process on an otherwise idle machine, and pytest-benchmark turns itself off
    under xdist (``--benchmark-only`` then stops with a usage error).
    """
    return 0
