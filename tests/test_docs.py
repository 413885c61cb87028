"""The examples in docs/usage.md and README.md run as written."""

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
    exec(compile(code, "README.md", "exec"), {})
