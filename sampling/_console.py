"""Console conventions shared by the commands: warnings once each, as one line."""

from __future__ import annotations

import sys
import threading
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager


def one_line(message: object) -> str:
    """A warning's text on one line (inner newlines and runs of spaces collapsed)."""
    return " ".join(str(message).split())


def print_warning(text: str) -> None:
    """``warning: <text>`` on stderr."""
    print(f"warning: {text}", file=sys.stderr)


@contextmanager
def collect_warnings(echo: Callable[[str], None] | None = None) -> Iterator[list[str]]:
    """Collect the distinct warnings raised inside the block, each shown once as one line.

    Python shows a warning once per code location, with the source line under it: a filter
    that warns from a shared lookup path would repeat the same sentence for every material,
    and tell the user nothing about the line. Here each distinct message counts once,
    whichever line raised it.

    Args:
        echo: called with each new message's text as it is raised (e.g. :func:`print_warning`);
            None: shown through the warnings module's usual display, once per message.

    Yields:
        The list the messages are appended to, in order of first appearance.
    """
    messages: list[str] = []
    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        text = one_line(message)
        if text in messages:
            return
        messages.append(text)
        if echo is None:
            previous(message, category, filename, lineno, file, line)
        else:
            echo(text)

    with warnings.catch_warnings():
        # Every occurrence must reach ``show``: Python's once-per-location registry would hide a
        # warning already raised in this process (an earlier run) from this block's list. A
        # filter the caller set to "error" still raises first.
        warnings.filterwarnings("always")
        for action, *rest in reversed(_error_filters()):
            warnings.filterwarnings(action, *rest)
        warnings.showwarning = show
        yield messages


def _error_filters() -> list[tuple]:
    """The caller's filters that turn warnings into errors, as ``filterwarnings`` arguments."""
    return [
        ("error", message.pattern if message else "", category, module.pattern if module else "", lineno)
        for action, message, category, module, lineno in warnings.filters
        if action == "error"
    ]


def thread_only_progress_lock() -> None:
    """Give tqdm a thread lock before its first bar, in this process: its default adds a multiprocessing RLock.

    Progress is only written by the process that owns the bar, and a multiprocessing lock is a named
    semaphore: a worker ended mid-run (the kernel warmer is terminated when a run stops) or an
    interrupted run leaves it for the resource tracker to report as "leaked" after the one line the
    interrupt prints. Called by the command line and by every worker process at its start.
    """
    from tqdm import tqdm

    tqdm.set_lock(threading.RLock())
