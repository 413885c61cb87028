"""`.ci/run` stops when it cannot install Mesa or Chromium (the tests that need them would not run)."""

import os
import pathlib
import shutil
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _fake(bin_dir: pathlib.Path, name: str, body: str) -> None:
    path = bin_dir / name
    path.write_text(f"#!/bin/sh\n{body}\n")
    path.chmod(0o755)


def test_a_failed_system_install_fails_ci_before_the_tests(tmp_path):
    repo, bin_dir = tmp_path / "repo", tmp_path / "bin"
    (repo / ".ci").mkdir(parents=True)
    bin_dir.mkdir()
    shutil.copy(ROOT / ".ci" / "run", repo / ".ci" / "run")
    _fake(bin_dir, "dpkg", "exit 1")  # nothing installed
    _fake(bin_dir, "apt-get", "echo 'E: unable to fetch' >&2; exit 100")
    marker = tmp_path / "went-on"
    _fake(bin_dir, "python3", f"touch {marker}; exit 3")  # what CI would run next
    env = {**os.environ, "PATH": f"{bin_dir}:/usr/bin:/bin"}
    got = subprocess.run(["bash", str(repo / ".ci" / "run")], env=env, capture_output=True, text=True, timeout=60)
    assert got.returncode == 1, (got.returncode, got.stderr)
    assert "error: could not install" in got.stderr and "chromium" in got.stderr
    assert not marker.exists()
