"""Reading a sweep's --out in the sweep tests: its complete result files and their rows."""

import pyarrow.parquet as pq


def results(out):
    """The task result files under ``out/results`` (not the temporary files of a write)."""
    return sorted(f for f in (out / "results").glob("*.parquet") if not f.name.startswith("."))


def rows(out):
    """Every row of every result file."""
    return [row for f in results(out) for row in pq.read_table(f).to_pylist()]
