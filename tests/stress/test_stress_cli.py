"""``texsim stress``: the table as Markdown or JSON, exit codes, and nothing half-written on failure."""

import json

import pytest

from sampling import cli, stress


def test_markdown_and_json_tables(tmp_path, capsys):
    md = tmp_path / "t.md"
    assert cli.main(["stress", "--group", "sizes", "--out", str(md)]) == 0
    text = md.read_text()
    assert text.startswith("### sizes") and "| 1x1/linear_mipmap_linear |" in text and "**NO**" not in text
    js = tmp_path / "t.json"
    assert cli.main(["stress", "--group", "lod", "--out", str(js)]) == 0
    records = json.loads(js.read_text())
    assert {r["group"] for r in records} == {"lod"} and all(r["passed"] for r in records)
    assert cli.main(["stress", "--group", "lod", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)[0]["name"] == "lod/nearest"


def test_bad_arguments_exit_2_and_write_nothing(tmp_path, capsys):
    assert cli.main(["stress", "--group", "nope"]) == 2
    assert "--group: unknown group 'nope'" in capsys.readouterr().err
    assert cli.main(["stress", "--out", str(tmp_path / "missing" / "t.md")]) == 2
    assert cli.main(["stress", "--format", "xml"]) == 2
    assert list(tmp_path.iterdir()) == []


def test_failure_mid_run_leaves_the_old_file(tmp_path, monkeypatch):
    out = tmp_path / "t.md"
    out.write_text("previous table")

    def boom(**kwargs):
        raise RuntimeError("kernel failed")

    monkeypatch.setattr(stress, "run_suite", boom)
    with pytest.raises(RuntimeError):
        cli.main(["stress", "--out", str(out)])
    assert out.read_text() == "previous table" and [p.name for p in tmp_path.iterdir()] == ["t.md"]


def test_a_case_over_its_bound_exits_1(tmp_path, monkeypatch, capsys):
    real = stress.run_suite

    def strict(**kwargs):
        results = real(**kwargs)
        results[0].bound = -1.0
        return results

    monkeypatch.setattr(stress, "run_suite", strict)
    assert cli.main(["stress", "--group", "sizes", "--out", str(tmp_path / "t.md")]) == 1
    assert "over their bound: sizes/1x1/linear_mipmap_linear" in capsys.readouterr().err
    assert "**NO**" in (tmp_path / "t.md").read_text()
