"""Worker processes beside a comparison: starting them safely, and compiling kernels ahead of the renders.

Warp compiles a module on one core the first time one of its kernels launches; with an empty
kernel cache a comparison's filters cost about 45 s of compiling, one filter after another,
while the second core mostly waits. :class:`KernelWarmer` runs every filter's lookups once, on a
few pixels and in reverse order, on a second process: what it compiles lands in Warp's kernel
cache (which Warp keeps consistent between processes), and the comparison, working forwards,
loads it from there instead of compiling it.
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from sampling._console import thread_only_progress_lock
from sampling._warp import init_warp


def spawn_context():
    """The multiprocessing context for texsim's workers: spawn (fork would copy Warp's threads mid-state)."""
    import multiprocessing

    return multiprocessing.get_context("spawn")


def end_with_parent(parent_pid: int, poll_s: float = 0.2) -> None:
    """End this worker process as soon as ``parent_pid`` is no longer its parent, however the parent died.

    A worker blocked on its task queue never hears of a parent killed with SIGKILL, and would keep its
    memory (and, through the descriptor it holds, multiprocessing's resource tracker) alive. A
    daemon thread polls the parent pid instead of relying on a parent-death signal: Linux sends
    that when the *thread* that started the worker ends, which a live parent's helper thread may
    do. Called first in every worker (a ``ProcessPoolExecutor`` initializer, or a target's first line).
    """
    import threading
    import time

    if os.getppid() != parent_pid:  # the parent died before this worker got here
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(poll_s)
        os._exit(1)  # no clean-up to run: a worker holds nothing the parent did not own

    threading.Thread(target=watch, name="texsim-parent-watch", daemon=True).start()


@contextmanager
def main_module_hidden() -> Iterator[None]:
    """Start worker processes without making them import the caller's ``__main__``.

    A spawned worker normally re-runs the main script (as ``__mp_main__``) before it takes any
    work; a script that calls ``run_comparison`` at top level, without an ``if __name__ ==
    "__main__"`` guard, would then start a comparison in every worker. The workers only need
    texsim's own modules, so the main script is hidden while they start.

    They also start with SIGINT ignored (a spawned interpreter keeps an inherited SIG_IGN): Ctrl-C
    reaches the whole process group, and the caller, not each worker with a traceback of its own,
    answers it by ending them.
    """
    import signal
    import threading

    main = sys.modules.get("__main__")
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if in_main_thread else None
    saved = {k: main.__dict__.pop(k) for k in ("__file__",) if main is not None and k in main.__dict__}
    spec = getattr(main, "__spec__", None)
    if main is not None:
        main.__spec__ = None
    try:
        yield
    finally:
        if main is not None:
            main.__dict__.update(saved)
            main.__spec__ = spec
        if in_main_thread:
            signal.signal(signal.SIGINT, previous)


def warm_kernels(scene_pickle: bytes, configs: list[tuple[dict[str, Any], bool]], device: str | None, stop,
                 parent_pid: int | None = None, done=None) -> None:  # fmt: skip
    """Run each (sampler fields, seamless) configuration's lookups, then its traces, on a few pixels per material.

    Args:
        scene_pickle: the comparison's scene (at its size, so that the same materials are on
            screen), pickled.
        configs: the configurations, in the order to compile them.
        device: the Warp device.
        stop: the read end of a pipe (or anything with ``poll()``); once it is readable (a byte
            sent, or the write end closed: the caller stopped or died), the worker ends after the
            configuration it is on.
        parent_pid: the caller's pid: the worker ends at once when the caller dies (:func:`end_with_parent`).
        done: the write end of a pipe (or None): one message after each configuration's lookups
            have run (their kernels compiled or loaded), so the caller knows where the worker is.
    """
    import pickle

    if parent_pid is not None:
        end_with_parent(parent_pid)

    from sampling.report.cost import DEFAULT_MODEL, frame_traces
    from sampling.report.replay import record_lookups
    from sampling.scene import render

    thread_only_progress_lock()
    warnings.simplefilter("ignore")  # the comparison itself reports every warning these lookups raise
    init_warp(device)
    base = render(pickle.loads(scene_pickle), filter="bilinear", device=device)
    tiny = record_lookups(base, device=device, limit=4)
    for sampler, seamless in configs:
        if stop.poll():
            return
        for batch in tiny:
            batch.replay(sampler, seamless)
        if done is not None:
            done.send_bytes(b"1")
    # Then the kernels of the configurations' texel traces and the cache simulation, which the
    # comparison's memory-traffic stage runs after the renders.
    pixels = int(base.image.shape[0] * base.image.shape[1])
    for k, (sampler, seamless) in enumerate(configs):
        if stop.poll():
            return
        traces = frame_traces(tiny, sampler, pixels, seamless)
        if k == 0:
            traces.cost(DEFAULT_MODEL, base.image.shape[:2])


def scene_pickle(scene) -> bytes | None:
    """The scene pickled for a worker, or None when it cannot be (then no worker is started)."""
    import pickle

    try:
        return pickle.dumps(scene)
    except (pickle.PicklingError, TypeError, AttributeError):  # e.g. Warp arrays cached on its textures
        return None


class KernelWarmer:
    """Compiles the configurations' kernels, last first, on a second process until :meth:`stop`.

    Args:
        scene: the comparison's scene, pickled (:func:`scene_pickle`) before any render touched it.
        configs: the configurations (``FilterConfig``), in report order.
        device: the Warp device.
    """

    def __init__(self, scene: bytes, configs, device: str | None):
        ctx = spawn_context()
        # A pipe, not an Event: it holds no named semaphore that an interrupted run could leave
        # behind, and the worker also sees the caller's death as the write end closing.
        reader, self._stop = ctx.Pipe(duplex=False)
        self._done, writer = ctx.Pipe(duplex=False)
        self._finished = 0
        order = [(c.sampler, c.seamless) for c in reversed(configs)]
        self._process = ctx.Process(target=warm_kernels, args=(scene, order, device, reader, os.getpid(), writer),
                                    daemon=True)  # fmt: skip
        with main_module_hidden():
            self._process.start()
        reader.close()
        writer.close()

    def finished(self) -> int:
        """How many configurations, counted from the end of the list, the worker has run so far."""
        try:
            while self._done is not None and self._done.poll():
                self._done.recv_bytes()
                self._finished += 1
        except (EOFError, OSError):  # the worker ended: it reports no more
            pass
        return self._finished

    def stop(self, timeout_s: float = 5.0) -> None:
        """End the worker: after the kernel it is compiling, or at once after ``timeout_s``."""
        if self._process is None:
            return
        self._stop.close()
        self._process.join(timeout_s)
        if self._process.is_alive():
            self._process.terminate()  # an unfinished build leaves only its own temporary folder
            self._process.join()
        self._process.close()
        self._done.close()
        self._process = self._stop = self._done = None


def compile_up_front(warmer: KernelWarmer, configs, tiny: dict, work) -> float:
    """Compile the configurations' lookup kernels on both cores; return the seconds it took.

    ``configs``: the comparison's ``FilterConfig`` list, as given to ``warmer``; ``tiny``: each
    lookups key's tiny batches; ``work``: the ``WorkProgress`` its ``compile`` stage is on.

    This process runs each configuration's tiny batches from the first, the warmer from the last,
    until they meet: the renders then load every kernel from Warp's cache.
    """
    work.start("compile")
    for k, config in enumerate(configs):
        if k >= len(configs) - warmer.finished():  # the worker has come this far from the other end
            break
        for batch in tiny[config.lookups_key]:
            batch.replay(config.sampler, config.seamless)
        work.fraction(min(1.0, (k + 1 + warmer.finished()) / len(configs)))
    return work.finish()
