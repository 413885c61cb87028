"""Launching kernels over both cores.

Warp runs a CPU launch as one serial loop on the calling thread, but releases the GIL while it
runs. ``parallel_launch`` therefore splits the work into contiguous tiles, one per worker thread,
each a launch whose last kernel argument is the tile's first index. On CUDA it is one launch.
"""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from functools import cache

# Below this many work items a second thread costs more than it saves (launch overhead ~20 µs).
MIN_ITEMS_PER_TILE = 4096


_THIS_THREAD = threading.local()
_LOADED: set = set()
_PENDING: dict = {}
_PENDING_GUARD = threading.Lock()


class _Compilers:
    """Daemon threads that load (compile, or read from Warp's cache) the modules of one set of compiler flags.

    Warp builds its precompiled header once per *thread* and set of CPU compiler flags (about 6 s
    of a core), and two threads launching the same new module at once both compile it. Loading
    every module on these threads pays the header once per thread and builds each module once
    (:func:`ensure_loaded` hands a second request for a module the first one's build). Daemon
    threads, so that an interrupted run does not wait for a build to finish before it exits.

    Args:
        threads: at most this many threads (None: one per core, :func:`_process_threads`).
        name: the threads' name prefix.
    """

    def __init__(self, threads: int | None, name: str) -> None:
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._threads = 0
        self._most = threads
        self._name = name
        self._guard = threading.Lock()

    def submit(self, job) -> Future:
        """``job()`` on a compile thread: its future."""
        with self._guard:
            if self._threads < (self._most or _process_threads()):
                threading.Thread(target=self._serve, name=f"{self._name}-{self._threads}", daemon=True).start()
                self._threads += 1
        done: Future = Future()
        self._jobs.put((job, done))
        return done

    def _serve(self) -> None:
        while True:
            job, done = self._jobs.get()
            try:
                done.set_result(job())
            except BaseException as error:  # noqa: BLE001 (handed to the waiting caller)
                done.set_exception(error)


# Modules with Warp's global flags (the lookups, the truth) compile on one thread per core. Modules
# with flags of their own (some texel traces, sampling.kernels.build) are few and cheap to build:
# one thread, so that a process pays their precompiled header once, not once per core.
_COMPILERS: dict = {None: _Compilers(None, "texsim-compile")}


def _compilers_for(module) -> _Compilers:
    import warp as wp

    flags = module.options.get("cpu_compiler_flags")
    if flags == wp.config.cpu_compiler_flags:
        flags = None
    with _PENDING_GUARD:
        compilers = _COMPILERS.get(flags)
        if compilers is None:
            compilers = _COMPILERS[flags] = _Compilers(1, f"texsim-compile-{len(_COMPILERS)}")
    return compilers


def ensure_loaded(kernel, device, wait: bool = True) -> None:
    """Load ``kernel``'s module on ``device`` (compiling it on a cold cache) on a compile thread, once.

    Every launch texsim makes calls this first (``parallel_launch`` does), so no other thread
    ever compiles: see :class:`_Compilers`. A build's error is raised here, and a later call tries
    again. ``wait=False`` only starts the load: a caller that knows a kernel it will launch later
    has it compiled on an idle core meanwhile (its error is raised by the launch's own call).
    """
    module = kernel.module
    key = (module, str(device))
    if key in _LOADED:
        return

    def load() -> None:
        import warp as wp

        try:
            wp.load_module(module, device=device)  # the variant (block size) a launch on device uses
            _LOADED.add(key)
        finally:
            with _PENDING_GUARD:
                _PENDING.pop(key, None)

    compilers = _compilers_for(module)
    with _PENDING_GUARD:
        pending = _PENDING.get(key)
        if pending is None and key not in _LOADED:
            pending = _PENDING[key] = compilers.submit(load)
    if pending is not None and wait:
        pending.result()


@contextmanager
def launch_threads(threads: int) -> Iterator[None]:
    """Within the block, the calling thread's launches use ``threads`` workers (:func:`cpu_threads`).

    For callers that run independent work on several threads themselves, one launch at a time each.
    """
    before = getattr(_THIS_THREAD, "threads", None)
    _THIS_THREAD.threads = threads
    try:
        yield
    finally:
        _THIS_THREAD.threads = before


def cpu_threads() -> int:
    """Worker threads for CPU launches: ``TEXSIM_THREADS`` or the usable core count (:func:`launch_threads` aside).

    Raises:
        ValueError: naming ``TEXSIM_THREADS`` when it is set but not a positive integer.
    """
    forced = getattr(_THIS_THREAD, "threads", None)
    return forced if forced is not None else _process_threads()


def _process_threads() -> int:
    """``TEXSIM_THREADS`` or the usable core count (:func:`cpu_threads` without :func:`launch_threads`)."""
    env = os.environ.get("TEXSIM_THREADS")
    if env is not None and env.strip():
        text = env.strip()
        if not (text.isascii() and text.isdigit()) or int(text) < 1:
            raise ValueError(f"TEXSIM_THREADS: expected a positive whole number of worker threads, got {env!r}")
        return int(text)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@cache
def _pool(threads: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(max_workers=threads, thread_name_prefix="texsim-launch")


def parallel_launch(
    kernel,
    n: int,
    inputs: list,
    device=None,
    threads: int | None = None,
    min_items_per_tile: int = MIN_ITEMS_PER_TILE,
    work=None,
) -> None:
    """Launch ``kernel`` over ``n`` items, split over CPU threads; ``inputs`` exclude the start index.

    Args:
        kernel: a Warp kernel whose last argument is ``start: int`` and whose thread ``tid`` works
            on item ``tid + start``; a kernel with a ``samples_per_thread`` attribute k works on
            items k·(tid + start) .. k·(tid + start) + k − 1 (those below n), and is launched over
            ceil(n / k) threads.
        n: number of work items.
        inputs: the kernel's other arguments, in order.
        device: Warp device (default: Warp's default device).
        threads: worker count (default :func:`cpu_threads`).
        min_items_per_tile: the fewest items worth a thread of their own (1 where each item is a
            long serial loop, as one simulated cache is).
        work: (n,) the work each item takes (e.g. the rows a trace kernel's sample writes), where it
            varies enough across the items that equal item counts would leave a thread idle: the
            tiles are then cut at equal shares of the work (a kernel without ``samples_per_thread``).
    """
    import warp as wp

    if n <= 0:
        return
    dev = wp.get_device(device)
    threads = cpu_threads() if threads is None else threads
    tiles = 1 if dev.is_cuda else max(1, min(threads, n // min_items_per_tile))
    per_thread = getattr(kernel, "samples_per_thread", 1)
    groups = -(-n // per_thread)
    ensure_loaded(kernel, dev)
    if tiles == 1:
        wp.launch(kernel, dim=groups, inputs=[*inputs, 0], device=dev)
        return
    bounds = [groups * k // tiles for k in range(tiles + 1)]
    if work is not None and per_thread == 1:
        import numpy as np

        done = np.cumsum(np.asarray(work, dtype=np.float64))
        cuts = np.searchsorted(done, done[-1] * np.arange(1, tiles) / tiles, side="right") if done[-1] > 0 else []
        bounds = [0, *(int(c) for c in cuts), groups]

    def run(k: int) -> None:
        if bounds[k + 1] > bounds[k]:
            wp.launch(kernel, dim=bounds[k + 1] - bounds[k], inputs=[*inputs, bounds[k]], device=dev)

    for future in [_pool(threads).submit(run, k) for k in range(tiles)]:
        future.result()
