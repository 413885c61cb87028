"""Running a sweep's tasks on Dask distributed: an in-process LocalCluster, or a running scheduler.

texsim's lookups already use every core a process is given, so the local cluster runs one worker
process per core with one thread each, and a task on any worker is told (``TEXSIM_THREADS``) to
use the threads its worker has. Results come back to this process, which alone writes ``--out``:
workers need texsim and the inputs, not the output folder.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import uuid
from collections.abc import Callable, Iterator

from sampling.sweep.tasks import Task, TaskResult, one_line, run_task

DASHBOARD = "127.0.0.1:0"
"""The local cluster's dashboard: this machine only, on a free port (several sweeps may run at once)."""


class SchedulerError(ValueError):
    """The scheduler given did not answer; the message is one line naming it."""


def usable_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int | None, timeout_s: float) -> Iterator:
    """A ``distributed.Client``: on ``scheduler`` (an address), else on a LocalCluster of ``workers``.

    Raises:
        SchedulerError: ``scheduler`` did not answer within ``timeout_s`` seconds.
    """
    from distributed import Client, LocalCluster

    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout=f"{timeout_s}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise SchedulerError(f"--scheduler: no Dask scheduler answered at {scheduler} within {timeout_s:g} s "
                                 f"({one_line(exc)})") from None  # fmt: skip
    else:
        cluster = LocalCluster(n_workers=workers or usable_cores(), threads_per_worker=1, processes=True,
                               dashboard_address=DASHBOARD, silence_logs=logging.ERROR)  # fmt: skip
        client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def dashboard(client) -> str | None:
    """The address of the scheduler's dashboard, where one is running."""
    try:
        if "dashboard" in client.scheduler_info().get("services", {}):
            return client.dashboard_link
    except (OSError, KeyError, AttributeError):
        pass
    return None


def run_tasks(client, tasks: list[Task], report: Callable[[Task], bool], on_result: Callable[[Task, TaskResult], None],
              desc: str = "texsim sweep") -> None:  # fmt: skip
    """Submit every task and hand each result to ``on_result`` as it finishes, under one progress bar.

    A task whose worker died (Dask gives up after its allowed failures) or whose result cannot be
    read comes back as a failed result with that one-line error. On an interrupt the tasks still
    queued or running are cancelled.
    """
    from distributed import as_completed
    from tqdm import tqdm

    if not tasks:
        return
    # Keys unique to this call: sweeps sharing a scheduler, and a task run again for its report in
    # the same process, never find another run's result under their key.
    run = uuid.uuid4().hex[:12]
    # Largest first (Dask runs higher priorities first): the last tasks to start are the short
    # ones, so the workers run out of work at nearly the same time.
    futures = {client.submit(run_task, t, report(t), pure=False, key=f"texsim-{t.id}-{run}",
                             priority=t.width * t.height): t for t in tasks}  # fmt: skip
    failed = 0
    # tqdm's estimate is the mean time of the finished tasks over the ones left
    with tqdm(total=len(tasks), desc=desc, unit="task", file=sys.stderr, smoothing=0) as bar:
        try:
            for future in as_completed(futures):
                task = futures.pop(future)
                try:
                    result = future.result()
                except Exception as exc:  # noqa: BLE001 - KilledWorker, a result that did not unpickle
                    result = TaskResult(task.id, False, one_line(exc))
                failed += not result.ok
                on_result(task, result)
                bar.set_postfix_str(f"{failed} failed" if failed else "", refresh=False)
                bar.update(1)
        finally:
            if futures:
                client.cancel(list(futures))
