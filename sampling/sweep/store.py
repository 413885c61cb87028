"""A sweep's folder: one Parquet file of rows per finished task, failures, reports, the index.

Layout under ``--out``: ``results/<task>.parquet`` (pyarrow; each written to a temporary name and
renamed, so a file is there whole or not at all), ``failures/<task>.json`` (the one-line error of
a task that failed, removed when it succeeds), ``reports/<task>/`` (its comparison report),
``images/`` (the sweep report's plots), ``index.html``, ``sweep.json`` (the tasks and their
states) and the marker ``.texsim-sweep``. A task is complete when its Parquet file reads back
with its id and the row count it must have, so a rerun skips exactly those.
"""

from __future__ import annotations

import json
import os
import shutil

from sampling._files import atomic_write, atomic_write_text

MARKER = ".texsim-sweep"
ENTRIES = frozenset({"results", "failures", "reports", "images", "index.html", "sweep.json", MARKER})
"""What a sweep folder holds; anything else is foreign and the sweep refuses the folder."""


class ForeignFolderError(ValueError):
    """``--out`` holds something a sweep did not write; the message names it."""


def _leftover(name: str) -> bool:
    # A temporary file of an atomic write (".index.html.xyz") or a report's staging folder that an
    # interrupted run left: the sweep's own, replaced or removed as it goes.
    return name.startswith(".") and any(name.startswith(f".{e}.") for e in ENTRIES)


def check_folder(out: str) -> None:
    """Fail unless ``out`` is absent, empty, or a sweep's folder holding only a sweep's entries.

    Raises:
        ForeignFolderError: naming the first foreign entry.
    """
    if not os.path.exists(out):
        return
    if not os.path.isdir(out):
        raise ForeignFolderError(f"--out: {out} is not a folder")
    names = sorted(os.listdir(out))
    if not names:
        return
    if MARKER not in names:
        raise ForeignFolderError(f"--out: {out} holds files that are not a sweep's (e.g. {names[0]!r}); "
                                 "give an empty or new folder")  # fmt: skip
    foreign = [n for n in names if n not in ENTRIES and not _leftover(n)]
    if foreign:
        raise ForeignFolderError(f"--out: {os.path.join(out, foreign[0])} is not a sweep's file; move it away")


def claim(out: str) -> None:
    """Create ``out`` and its sub-folders, mark it as a sweep's folder, remove half-written results."""
    for sub in ("results", "failures", "reports", "images"):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
    results = os.path.join(out, "results")
    for name in os.listdir(results):  # a write a killed run left half done: its task runs again
        if name.startswith(".") and name.endswith(".parquet"):
            os.unlink(os.path.join(results, name))
    marker = os.path.join(out, MARKER)
    if not os.path.exists(marker):
        atomic_write_text(marker, "texsim sweep output folder\n")


def _rows_path(out: str, task_id: str) -> str:
    return os.path.join(out, "results", f"{task_id}.parquet")


def is_complete(out: str, task_id: str, rows: int) -> bool:
    """Whether the task's Parquet file is there, readable, its own, with ``rows`` rows."""
    import pyarrow.parquet as pq

    try:
        meta = pq.read_metadata(_rows_path(out, task_id))
        kv = meta.metadata or {}
        return meta.num_rows == rows and kv.get(b"texsim_task") == task_id.encode()
    except (OSError, ValueError):  # absent, truncated or not Parquet: the task runs again
        return False


def write_rows(out: str, task_id: str, rows: list[dict]) -> None:
    """Write a finished task's rows as ``results/<task>.parquet``, atomically; clear its failure."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows)
    table = table.replace_schema_metadata({"texsim_task": task_id, "texsim_rows": str(len(rows))})
    atomic_write(_rows_path(out, task_id), lambda tmp: pq.write_table(table, tmp), suffix=".parquet")
    failure = os.path.join(out, "failures", f"{task_id}.json")
    if os.path.exists(failure):
        os.unlink(failure)


def write_failure(out: str, task_id: str, axes: dict, error: str) -> None:
    """Record a failed task's one-line error as ``failures/<task>.json``."""
    atomic_write_text(os.path.join(out, "failures", f"{task_id}.json"), json.dumps({**axes, "error": error}, indent=1))


def read_failure(out: str, task_id: str) -> str | None:
    """The recorded error of a task, or None."""
    try:
        with open(os.path.join(out, "failures", f"{task_id}.json"), encoding="utf-8") as fh:
            return json.load(fh)["error"]
    except (OSError, ValueError, KeyError):
        return None


def read_rows(out: str, task_ids: list[str]):
    """The rows of the given complete tasks as one pyarrow Table (columns unified across tasks)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables = [pq.read_table(_rows_path(out, t)) for t in task_ids]
    if not tables:
        return pa.table({})
    return pa.concat_tables([t.replace_schema_metadata(None) for t in tables], promote_options="permissive")


def report_path(out: str, task_id: str) -> str:
    """The folder of a task's comparison report."""
    return os.path.join(out, "reports", task_id)


def has_report(out: str, task_id: str) -> bool:
    """Whether the task's comparison report is there."""
    return os.path.isfile(os.path.join(report_path(out, task_id), "index.html"))


def remove_report(out: str, task_id: str) -> None:
    """Remove a task's comparison report (one the index does not link)."""
    shutil.rmtree(report_path(out, task_id), ignore_errors=True)


def write_report_files(out: str, task_id: str, files: dict[str, bytes]) -> None:
    """Write a task's comparison report from its files: into a staging folder, then renamed in place."""
    final = report_path(out, task_id)
    staging = os.path.join(out, "reports", f".reports.{task_id}")
    shutil.rmtree(staging, ignore_errors=True)
    try:
        for rel, data in files.items():
            path = os.path.join(staging, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "wb") as fh:
                fh.write(data)
        if os.path.exists(final):
            shutil.rmtree(final)
        os.replace(staging, final)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
