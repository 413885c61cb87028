"""``texsim stress``: run the numerical stress suite and write its float32-vs-float64 error table."""

from __future__ import annotations

import argparse
import json
import sys

from sampling import stress
from sampling._files import atomic_write_text, check_output_file
from sampling._warp import init_warp
from sampling.cli import UsageError

FORMATS = ("markdown", "json")


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``texsim stress``."""
    p = sub.add_parser("stress", help="measure float32 against float64 on the stress cases (docs/stability.md)")
    p.add_argument("--out", metavar="FILE", help="write the table to FILE (default: stdout)")
    p.add_argument("--format", choices=FORMATS, help="markdown or json (default: from FILE's extension, else markdown)")
    p.add_argument("--group", action="append", metavar="GROUP",
                   help="run only this group (repeatable): grazing, derivatives, large_uv, lod, sizes, aniso, "
                        "ewa, sat, cube")  # fmt: skip
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the suite; exit status 0 when every case is within its bound, 1 otherwise, 2 on bad arguments."""
    fmt = args.format or ("json" if args.out and args.out.lower().endswith(".json") else "markdown")
    groups = sorted({c.group for c in stress.stress_cases()})
    for g in args.group or ():
        if g not in groups:
            raise UsageError(f"--group: unknown group {g!r}; valid: {', '.join(groups)}")
    if args.out:
        try:  # the suite takes minutes: an unwritable --out must fail before it, not after
            check_output_file(args.out)
        except ValueError as exc:
            raise UsageError(f"--out: {exc}") from None
    init_warp()
    results = stress.run_suite(groups=args.group)
    if fmt == "json":
        text = json.dumps(stress.to_records(results), indent=2) + "\n"
    else:
        text = stress.to_markdown(results)
    if args.out:
        atomic_write_text(args.out, text)
    else:
        sys.stdout.write(text)
    failed = [r.name for r in results if not r.passed]
    if failed:
        print(f"texsim stress: {len(failed)} case(s) over their bound: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0
