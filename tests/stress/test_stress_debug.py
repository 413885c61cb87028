"""A pass of texsim's kernels under Warp's debug mode, where every array index is bounds-checked.

First proven: the same subprocess set-up aborts on a deliberate out-of-bounds read in debug mode
and does not in release mode, so a clean debug pass means something.
"""

import os
import subprocess
import sys

import pytest

SCRIPT = os.path.join(os.path.dirname(__file__), "debug_pass.py")


def run(*args, timeout=300):
    env = dict(os.environ, TEXSIM_THREADS="1")  # Warp 1.19 debug CPU kernels crash under concurrent launches
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True, timeout=timeout, env=env)


@pytest.mark.parametrize("offset", [1, 4, -5])
def test_debug_mode_aborts_on_an_out_of_bounds_read(offset):
    res = run("oob", str(offset))
    assert res.returncode != 0
    assert "Assertion failed" in res.stderr and "arr.shape[0]" in res.stderr
    assert "OOB-RESULT" not in res.stdout


def test_release_mode_does_not_see_it():
    res = run("oob", "1", "release")
    assert res.returncode == 0 and "OOB-RESULT" in res.stdout


def test_negative_indices_wrap_even_in_debug_mode():
    """Documented limit: a[-1] is not an error in Warp, so the suite's own index checks must cover i < 0."""
    res = run("oob", "-1")
    assert res.returncode == 0 and "OOB-RESULT [3.0, 0.0, 1.0, 2.0]" in res.stdout


def test_kernels_stay_in_bounds_under_debug_mode():
    res = run("suite")
    assert res.returncode == 0, res.stderr[-2000:]
    assert "DEBUG PASS OK" in res.stdout and "mode=debug" in res.stdout
