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


LOCAL_CONFIG = {
    "distributed.scheduler.worker-saturation": 1.0,
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.system-monitor.disk": False,
    "distributed.worker.memory.monitor-interval": "500ms",
    "distributed.worker.profile.interval": "100ms",
}
"""The local cluster's Dask settings, where the user's Dask configuration leaves them at Dask's defaults.

Saturation 1.0: a worker holds only the task it runs and the scheduler keeps the rest, so whichever
worker finishes first takes the largest task left (at Dask's 1.1 each one-thread worker holds a
second task, and near the end one worker can sit idle while the other still has one queued).

The rest are polling rates. By default every scheduler, nanny and worker measures its event loop
every 20 ms and reads psutil's counters every 0.5 s, each nanny its worker's memory every 0.1 s,
each worker its task's stack every 10 ms. A LocalCluster's scheduler and nannies share the sweep's
own process, whose polling then took about a tenth of a core beside the tasks (a second worker's
share on 2 cores); at these rates it takes about half as much, and the dashboard, its profiles and
the nannies' memory limit still work.
"""


def local_config() -> dict:
    """:data:`LOCAL_CONFIG`, less the keys the user's Dask configuration sets to other than Dask's defaults."""
    import dask.config

    defaults = dask.config.merge(*dask.config.defaults)
    return {k: v for k, v in LOCAL_CONFIG.items()
            if dask.config.get(k, None) == dask.config.get(k, None, config=defaults)}  # fmt: skip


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
    import dask.config
    from distributed import Client, LocalCluster

    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout=f"{timeout_s}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise SchedulerError(f"--scheduler: no Dask scheduler answered at {scheduler} within {timeout_s:g} s "
                                 f"({one_line(exc)})") from None  # fmt: skip
    else:
        with dask.config.set(local_config()):  # the scheduler reads it here, the nannies hand it on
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
    # ones, so the workers run out of work at nearly the same time. Submitted in that order too:
    # the first few go to the workers as they arrive, before Dask queues the rest by priority.
    ordered = sorted(tasks, key=lambda t: t.width * t.height, reverse=True)
    futures = {client.submit(run_task, t, report(t), pure=False, key=f"texsim-{t.id}-{run}",
                             priority=t.width * t.height): t for t in ordered}  # fmt: skip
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
