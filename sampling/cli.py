"""The ``texsim`` command line: argparse subcommands, one module each under ``sampling.commands``.

Every subcommand module exposes ``add_parser(subparsers)`` and ``run(args) -> int``. Bad arguments
are reported as one line on stderr with exit code 2, before any work is done.
"""

from __future__ import annotations

import argparse
import errno
import gc
import importlib
import os
import signal
import sys
import threading

from sampling import __version__
from sampling._console import thread_only_progress_lock

# Subcommands, in the order ``texsim --help`` lists them. A module that is missing is skipped, so a
# partial install still answers ``--help``.
COMMANDS = ("info", "render", "compare", "sweep", "stress")


class UsageError(Exception):
    """A bad command-line argument: reported as one line on stderr, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, not argparse's usage dump
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    """Build the ``texsim`` parser with every available subcommand."""
    parser = _Parser(prog="texsim", description="texsim: a texture-sampling simulator.")
    parser.add_argument("--version", action="version", version=f"texsim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"sampling.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"sampling.commands.{name}":
                raise
            continue
        module.add_parser(sub)
    return parser


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that every ``finally`` and ``with`` block cleans up."""


# Write errors that come from the machine, not from texsim: one line naming the file, no traceback.
_ENVIRONMENT_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EROFS, errno.EFBIG, errno.EPIPE}


def _raise_terminated(signum, frame) -> None:
    raise Terminated()


def _error(text: str) -> None:
    try:
        print(f"texsim: {text}", file=sys.stderr, flush=True)
    except OSError:  # stderr itself is gone: nothing left to tell
        pass


def _flush_stdout() -> OSError | None:
    """Flush stdout now; on failure point it at /dev/null, so the exit's own flush cannot fail again."""
    try:
        sys.stdout.flush()
        return None
    except OSError as exc:
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass
        return exc


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``texsim`` console script.

    Exit codes: 0 done, 1 a command's own failure (``texsim stress``: a case over its bound), 2 bad
    input or an unusable machine resource (full disk, not enough memory), 130 interrupted (Ctrl-C),
    143 terminated (SIGTERM); each but 0 and 1 with one line on stderr and no traceback.
    """
    in_main_thread = threading.current_thread() is threading.main_thread()

    thread_only_progress_lock()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if in_main_thread else None
    saved = sys.stdout
    if saved is not None and not isinstance(saved, _WatchedStream):
        sys.stdout = _WatchedStream(saved)
    try:
        code = _main(argv)
        if code in (130, 143):
            # The interrupted work's objects sit in reference cycles with its traceback's frames;
            # collected now, their finalizers (worker queues, semaphores) run before the exit, not
            # as "leaked semaphore" warnings after it.
            gc.collect()
        return code
    finally:
        sys.stdout = saved
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)


class _WatchedStream:
    """A text stream whose write errors say they came from it (a full disk behind ``> file``)."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except OSError as exc:
            exc.texsim_stdout = True
            raise

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as exc:
            exc.texsim_stdout = True
            raise

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def _check_environment() -> None:
    """The environment variables texsim reads, checked before any work (a bad one is a usage error)."""
    from sampling._launch import cpu_threads

    try:
        cpu_threads()
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)  # for reports that say how to rerun them
        if args.command is None:
            parser.print_help()
            return 0
        _check_environment()
        code = int(args.run(args) or 0)
        failed = _flush_stdout()
        if failed is not None:
            _error(f"error: writing to stdout: {failed.strerror or failed}")
            return 2
        return code
    except UsageError as exc:
        _error(f"error: {exc}")
        return 2
    except KeyboardInterrupt:
        _flush_stdout()
        _error("interrupted")
        return 130
    except Terminated:
        _flush_stdout()
        _error("terminated (SIGTERM)")
        return 143
    except MemoryError:
        _flush_stdout()
        _error("error: out of memory (the estimate made before the work was too low; see docs/stability.md)")
        return 2
    except OSError as exc:
        if exc.errno not in _ENVIRONMENT_ERRNOS:
            raise
        to_stdout = getattr(exc, "texsim_stdout", False)
        _flush_stdout()
        where = "writing to stdout" if to_stdout else f"writing {exc.filename}" if exc.filename else "writing"
        kept = "" if to_stdout else "; nothing was replaced"  # files are written whole or not at all
        _error(f"error: {where}: {exc.strerror or exc}{kept}")
        return 2


if __name__ == "__main__":
    # Run as ``python -m sampling.cli`` this file is ``__main__``, a second copy of the module: the
    # commands raise ``sampling.cli.UsageError``, which this copy's ``except UsageError`` would not catch.
    from sampling.cli import main as _main_of_the_module

    sys.exit(_main_of_the_module())
