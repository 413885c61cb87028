"""Launching kernels over both cores.

Warp runs a CPU launch as one serial loop on the calling thread, but releases the GIL while it
runs. ``parallel_launch`` therefore splits the work into contiguous tiles, one per worker thread,
each a launch whose last kernel argument is the tile's first index. On CUDA it is one launch.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from functools import cache

# Below this many work items a second thread costs more than it saves (launch overhead ~20 µs).
MIN_ITEMS_PER_TILE = 4096


_THIS_THREAD = threading.local()
_LOADED: set = set()
_LOAD_LOCKS: dict = {}
_LOAD_LOCKS_GUARD = threading.Lock()


def ensure_loaded(kernel, device) -> None:
    """Compile (or read from Warp's cache) and load ``kernel``'s module on ``device``, once.

    Warp compiles a module on its first launch, and two threads launching the same new module at
    once both compile it (nothing in ``Module.load`` serialises one module's build): with a cold
    cache that doubled the cost of every kernel whose first launch is split over threads. Every
    threaded launch calls this first; a second thread waits for the first one's build.
    """
    import warp as wp

    module = kernel.module
    key = (id(module), str(device))
    if key in _LOADED:
        return
    with _LOAD_LOCKS_GUARD:
        lock = _LOAD_LOCKS.setdefault(key, threading.Lock())
    with lock:
        if key not in _LOADED:
            wp.load_module(module, device=device)  # the variant (block size) a launch on device uses
            _LOADED.add(key)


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
    if forced is not None:
        return forced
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
