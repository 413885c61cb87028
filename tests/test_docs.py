"""The examples in docs/usage.md and README.md run as written."""

import contextlib
import io
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


def examples(name):
    text = (ROOT / name).read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


@pytest.mark.parametrize("code", examples("docs/usage.md"), ids=lambda c: c.splitlines()[-1][:40])
def test_usage_examples_run(code):
    exec(compile(code, "docs/usage.md", "exec"), {})


@pytest.mark.parametrize("code", examples("README.md"), ids=lambda c: c.splitlines()[-1][:40])
def test_readme_example_runs(code):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    if "levels built of" in code:
        check_library_example(code, out.getvalue())


def check_library_example(code: str, printed: str) -> None:
    """The library example prints what its comments say: λ = 2, 4 texels read, 3 of 10 levels built."""
    assert "λ = 2, 4 texels read" in code and "# 3 of 10" in code  # the claims checked below
    first, second = printed.strip().splitlines()
    shape, lod, texels = re.fullmatch(r"(\(.*\)) (\S+) (\S+)", first).groups()
    assert shape == "(1080, 1920, 1)"
    assert float(lod) == pytest.approx(2.0, abs=1e-6)
    assert float(texels) == pytest.approx(4.0, abs=1e-9)
    assert second == "3 levels built of 10"
