"""The ``texsim`` command line: argparse subcommands, one module each under ``sampling.commands``.

Every subcommand module exposes ``add_parser(subparsers)`` and ``run(args) -> int``. Bad arguments
are reported as one line on stderr with exit code 2, before any work is done.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Subcommands, in the order ``texsim --help`` lists them. A module that is missing is skipped, so a
# partial install still answers ``--help``.
COMMANDS = ("info", "render", "compare", "stress")


class UsageError(Exception):
    """A bad command-line argument: reported as one line on stderr, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, not argparse's usage dump
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    """Build the ``texsim`` parser with every available subcommand."""
    from sampling import __version__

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


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``texsim`` console script."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)  # for reports that say how to rerun them
        if args.command is None:
            parser.print_help()
            return 0
        return int(args.run(args) or 0)
    except UsageError as exc:
        print(f"texsim: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
