"""``texsim sweep``: comparisons over scenes x textures x sizes on Dask, rows kept as Parquet.

Every axis is checked, ``--out`` inspected and the scheduler reached before a task starts; a bad
one is one line on stderr and exit 2. Each finished task's rows are written at once, so an
interrupted sweep rerun with the same SPEC runs only what is missing. The exit status is the
number of failed tasks (capped at 100), 0 when every task ran.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import json
import os
import sys
import time

from sampling.cli import UsageError

FAILED_CAP = 100


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``texsim sweep``."""
    p = sub.add_parser("sweep", help="comparisons over scenes, textures, sizes and filters on Dask (Parquet + HTML)")
    p.add_argument("spec", nargs="?", metavar="SPEC",
                   help="TOML or JSON file with scenes, textures, sizes, filters, derivatives, repeats")  # fmt: skip
    for key, what in (("scenes", "embedded names or scene files"), ("textures", "image files, globs or "
                      "procedural:NAME[:SIZE]"), ("sizes", "WxH"), ("filters", "--filters names"),
                      ("derivatives", "LOD sources")):  # fmt: skip
        p.add_argument(f"--{key}", default=None, help=f"comma-separated {what} (replaces the SPEC's {key})")
    p.add_argument("--repeats", type=int, default=None, help="timed replays per configuration (replaces the SPEC's)")
    p.add_argument("--out", default="sweep", help="output folder: results/*.parquet, index.html (default ./sweep)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:8786); default: a LocalCluster in this process")
    p.add_argument("--workers", type=int, default=None,
                   help="LocalCluster worker processes, one thread each (default: one per usable core)")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for --scheduler to answer (default 10)")
    p.add_argument("--reports", action="store_true",
                   help="write every task's comparison report (default: the best, median and worst per configuration)")
    p.add_argument("--truth-strata", type=int, default=64, help="compare's --truth-strata for every task")
    p.add_argument("--cache", default="32K,128,2,tiled,rgba8", help="compare's --cache for every task")
    p.add_argument("--device", default="cpu", help="Warp device of every task")
    p.add_argument("--no-truth-cache", dest="truth_cache", action="store_false", help="compare's --no-truth-cache")
    p.set_defaults(run=run)


def plan(args: argparse.Namespace):
    """The sweep's tasks from SPEC and flags; UsageError (one line) on anything wrong."""
    from sampling.sweep.plan import TaskOptions, build_tasks
    from sampling.sweep.spec import SpecError, load_spec, with_flags

    try:
        spec = load_spec(args.spec) if args.spec else None
        flags = {k: getattr(args, k) for k in ("scenes", "textures", "sizes", "filters", "derivatives")}
        if args.repeats is not None:
            flags["repeats"] = args.repeats
        if spec is None and flags["scenes"] is None:
            raise SpecError("SPEC: give a SPEC file or --scenes")
        spec = with_flags(spec, flags)
        return build_tasks(spec, TaskOptions(args.truth_strata, args.cache, args.device, args.truth_cache))
    except SpecError as exc:
        raise UsageError(str(exc)) from None


def run(args: argparse.Namespace) -> int:
    """Run the sweep: check everything, run the missing tasks, write the reports and the index."""
    from sampling.commands.compare import check_out_dir, command_line
    from sampling.sweep import store
    from sampling.sweep.engine import SchedulerError, dashboard, dask_client

    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers: must be >= 1, got {args.workers}")
    if args.timeout <= 0:
        raise UsageError(f"--timeout: must be > 0, got {args.timeout}")
    tasks = plan(args)
    check_out_dir(args.out)
    try:
        store.check_folder(args.out)
    except store.ForeignFolderError as exc:
        raise UsageError(str(exc)) from None
    todo = [t for t in tasks if not store.is_complete(args.out, t.id, len(t.configs))]
    print(f"texsim sweep: {len(tasks)} tasks, {len(tasks) - len(todo)} already done, {len(todo)} to run",
          file=sys.stderr)  # fmt: skip
    failed = 0
    with contextlib.ExitStack() as stack:
        clients = []

        def client():
            if not clients:  # reached before the first task, and only when there is work for it
                try:
                    clients.append(stack.enter_context(dask_client(args.scheduler, args.workers, args.timeout)))
                except SchedulerError as exc:
                    raise UsageError(str(exc)) from None
                link = dashboard(clients[0])
                if link:
                    print(f"Dask dashboard: {link}", file=sys.stderr)
            return clients[0]

        if todo:
            client()
        with _out_full(args.out, tasks):
            store.claim(args.out)
            written: list[str] = []
            if todo:
                failed, written = _run_tasks(args, client(), tasks, todo)
            done, rows = _done_rows(args.out, tasks)
            wanted = _wanted_reports(args, done, rows)
            for task_id in written if not args.reports else ():  # written as they ran, not linked
                if task_id not in wanted:
                    store.remove_report(args.out, task_id)
            missing = [t for t in done if t.id in wanted and not store.has_report(args.out, t.id)]
            if missing:
                _run_reports(client(), args.out, missing)
    with _out_full(args.out, tasks):
        _write_index(args.out, tasks, done, rows, command_line(args.argv))
    print(f"sweep report: {os.path.join(args.out, 'index.html')}")
    if failed:
        print(f"texsim sweep: {failed} of {len(todo)} tasks failed (failures/ and the report list them)",
              file=sys.stderr)  # fmt: skip
    return min(failed, FAILED_CAP)


# Errors of the folder under --out rather than of a task: the sweep stops (nothing is recorded as a
# task's failure), and what it wrote whole stays for the rerun.
_OUT_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.EFBIG})


@contextlib.contextmanager
def _out_full(out: str, tasks):
    """Turn a full disk (or quota, read-only, I/O error) under ``out`` into one UsageError line."""
    from sampling.sweep import store

    try:
        yield
    except OSError as exc:
        if exc.errno not in _OUT_ERRNOS:
            raise
        where = f" ({exc.filename})" if exc.filename else ""
        done = sum(store.is_complete(out, t.id, len(t.configs)) for t in tasks)
        raise UsageError(f"--out {out}: {os.strerror(exc.errno)}{where}; the sweep stopped with {done} of "
                         f"{len(tasks)} tasks' results complete there: make room and run the same command "
                         "again to resume") from None  # fmt: skip


# Running a task again for its comparison report costs about this many times what writing the
# report as the task runs does (3.8 s of CPU against 0.4 s for a 12-task bench sweep's tasks).
REPORT_RERUN_COST = 10.0


def _reports_as_they_run(args, tasks) -> bool:
    """Whether the first pass writes every task's report (the unwanted ones removed after it).

    The index links each configuration's best, median and worst task: at most three per
    configuration. Writing every report as its task runs is cheaper than running those tasks
    again unless the sweep has many more tasks than that.
    """
    if args.reports:
        return True
    configs = max((len(t.configs) for t in tasks), default=0)
    return len(tasks) <= REPORT_RERUN_COST * min(len(tasks), 3 * configs)


def _run_tasks(args, client, tasks, todo) -> tuple[int, list[str]]:
    """Run ``todo``, keeping each result as it comes: the number that failed, and the tasks whose report was written.

    Reports are written as the tasks run when that is cheaper than running the linked tasks again
    (:func:`_reports_as_they_run`); the caller removes the ones the index does not link.
    """
    from sampling.sweep import store
    from sampling.sweep.engine import run_tasks

    failed = 0
    written: list[str] = []

    def keep(task, result) -> None:
        nonlocal failed
        if result.ok and len(result.rows) == len(task.configs):
            store.write_rows(args.out, task.id, result.rows)
        else:
            failed += 1
            error = result.error or f"{len(result.rows)} rows for {len(task.configs)} configurations"
            store.write_failure(args.out, task.id, task.axes(), error)
        if result.report_files:
            store.write_report_files(args.out, task.id, result.report_files)
            written.append(task.id)

    with_report = _reports_as_they_run(args, tasks)
    run_tasks(client, todo, lambda t: with_report, keep)
    return failed, written


def _done_rows(out: str, tasks) -> tuple[list, list[dict]]:
    """The tasks whose results are complete under ``out``, and their rows (read once)."""
    from sampling.sweep import store

    done = [t for t in tasks if store.is_complete(out, t.id, len(t.configs))]
    return done, store.read_rows(out, [t.id for t in done]).to_pylist()


def _wanted_reports(args, done, rows) -> set[str]:
    """The complete tasks whose comparison report the index links: all with ``--reports``, else the cases'."""
    from sampling.sweep.aggregate import summarise

    if args.reports:
        return {t.id for t in done}
    return {task_id for s in summarise(rows) for task_id in s.cases.values()}


def _run_reports(client, out: str, tasks) -> None:
    """Run ``tasks`` again for their comparison reports (their rows stay those of the first run)."""
    from sampling.sweep import store
    from sampling.sweep.engine import run_tasks

    def keep(task, result) -> None:
        if result.report_files:
            store.write_report_files(out, task.id, result.report_files)
        else:
            print(f"texsim sweep: the report of task {task.id} failed: {result.error}", file=sys.stderr)

    run_tasks(client, tasks, lambda t: True, keep, desc="texsim sweep reports")


def _write_index(out: str, tasks, done, rows, command: str) -> None:
    """The page and sweep.json over every task: ``done`` (complete) with their ``rows``, the rest failed or not run."""
    from sampling._files import atomic_write_text
    from sampling.sweep import store
    from sampling.sweep.page import write_page

    failures = {t.id: e for t in tasks if t not in done and (e := store.read_failure(out, t.id)) is not None}
    reports = {t.id for t in tasks if store.has_report(out, t.id)}
    write_page(out, tasks, rows, failures, reports, command)
    state = [{**t.axes(), "state": "done" if t in done else "failed" if t.id in failures else "not run",
              "error": failures.get(t.id, ""), "report": t.id in reports} for t in tasks]  # fmt: skip
    atomic_write_text(os.path.join(out, "sweep.json"),
                            json.dumps({"command": command, "written_at": time.time(), "tasks": state}, indent=1))
