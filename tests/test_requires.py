"""Missing real drivers and browsers: failures under CI=true, skips with their reason elsewhere."""

import pathlib
import subprocess
import sys

import pytest
from child_env import user_environment

TESTS = pathlib.Path(__file__).resolve().parent
ROOT = TESTS.parent


def _pytest(args: list[str], ci: bool, extra_env: dict[str, str] | None = None, cwd=ROOT):
    env = user_environment()
    env.pop("CI", None)
    env.update(extra_env or {})
    if ci:
        env["CI"] = "true"
    return subprocess.run([sys.executable, "-m", "pytest", "-n", "0", "-p", "no:randomly", "-p", "no:cacheprovider",
                           *args],
                          cwd=cwd, env=env, capture_output=True, text=True, check=False, timeout=600)


def test_unavailable_fails_in_ci_and_skips_with_its_reason_elsewhere(tmp_path):
    tmp_path.joinpath("test_needs_it.py").write_text(
        f"import sys\nsys.path.insert(0, {str(TESTS)!r})\nfrom requires import unavailable\n\n"
        "def test_it():\n    unavailable('no frobnicator here:\\n apt-get install frobnicator')\n")
    ci = _pytest(["-q", "-ra", "test_needs_it.py"], ci=True, cwd=tmp_path)
    assert ci.returncode == 1, ci.stdout
    assert "CI=true and no frobnicator here: apt-get install frobnicator" in ci.stdout
    local = _pytest(["-q", "-ra", "test_needs_it.py"], ci=False, cwd=tmp_path)
    assert local.returncode == 0, local.stdout
    assert "SKIPPED" in local.stdout and "no frobnicator here: apt-get install frobnicator" in local.stdout


@pytest.mark.parametrize("ci", [True, False])
def test_a_broken_mesa_fails_the_crosscheck_in_ci(ci):
    broken = {"LIBGL_DRIVERS_PATH": "/nonexistent", "GBM_DRIVERS_PATH": "/nonexistent",
              "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json"}
    got = _pytest(["-q", "-ra", "tests/test_gl_crosscheck.py", "-k", "test_anisotropic_profiles_match_driver"],
                  ci=ci, extra_env=broken)
    if ci:
        assert got.returncode == 1 and "CI=true and no EGL device for Mesa" in got.stdout, got.stdout[-3000:]
    else:
        assert got.returncode == 0 and "SKIPPED" in got.stdout and "no EGL device for Mesa" in got.stdout, got.stdout


def test_a_cpu_only_run_says_the_cuda_variants_did_not_run():
    import warp as wp

    got = _pytest(["-q", "tests/test_architecture.py", "-k", "test_cycle_detection_finds_a_cycle"], ci=False)
    assert got.returncode == 0, got.stdout
    said = [line for line in got.stdout.splitlines() if "cuda:0 variants did not run" in line]
    assert len(said) == (0 if wp.is_cuda_available() else 1), got.stdout
