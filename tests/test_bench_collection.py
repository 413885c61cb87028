"""`pytest bench --benchmark-only` (README, docs/performance.md) collects every benchmark."""

import ast
import pathlib
import subprocess
import sys

from child_env import user_environment

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _benchmark_functions() -> set[str]:
    out = set()
    for path in ROOT.joinpath("bench").glob("bench_*.py"):
        tree = ast.parse(path.read_text())
        tests = (n.name for n in tree.body if isinstance(n, ast.FunctionDef) and n.name.startswith("test"))
        out |= {f"{path.name}::{name}" for name in tests}
    return out


def test_the_documented_command_collects_every_benchmark():
    wanted = _benchmark_functions()
    assert len(wanted) >= 10
    proc = subprocess.run([sys.executable, "-m", "pytest", "bench", "--benchmark-only", "--collect-only", "-q",
                           "-p", "no:randomly", "-p", "no:cacheprovider"],
                          cwd=ROOT, env=user_environment(), capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    ids = [line for line in proc.stdout.splitlines() if "::" in line]
    collected = {line.split("/", 1)[1].split("[")[0] for line in ids}
    assert collected == wanted
    assert len(ids) == len(set(ids)), "a benchmark was collected twice"
