"""What the command line's subcommands share (compiler/cli.py, compiler/commands.py): argument
types that refuse bad values when the options are read, and the schedule output (`--json`, `-o`)."""
from __future__ import annotations

import argparse
import json
import math
import sys


def output_args(p: argparse.ArgumentParser) -> None:
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="write the schedule as JSON on stdout")
    out.add_argument("-o", "--output", help="write the schedule as JSON to this file")
    p.add_argument("--force", action="store_true", help="let -o overwrite an existing file")


def positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{value} must be positive")
    return value


def seconds(text: str) -> float:
    """A time limit: a finite number of seconds above 0 (0, negative, nan and inf are refused: none
    of them means "no limit"; leave the option out for that)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text} must be a finite number of seconds above 0 "
                                         "(leave the option out for no limit)")
    return value


def gap_fraction(text: str) -> float:
    """A relative MIP gap: a finite number in [0, 1) (0 proves optimality)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value) or not 0 <= value < 1:
        raise argparse.ArgumentTypeError(f"{text} must be a relative gap from 0 (prove optimality) up to, "
                                         "not including, 1 (e.g. 0.05 for 5 percent)")
    return value


def check_output(args, program: str) -> None:
    """Refuse an -o target that cannot be written, before any work (the result would be lost)."""
    if getattr(args, "output", None):
        from tgolc.compiler.output import check_target
        check_target(args.output, args.force, protect=(program,), what="schedule")


def write_output(args, documents: list[dict], program: str) -> None:
    """--json to stdout (one object per line), -o to a file that is never silently overwritten,
    written atomically (compiler/output.py)."""
    text = "".join(json.dumps(d) + "\n" for d in documents)
    if args.json:
        sys.stdout.write(text)
        return
    if args.output:
        from tgolc.compiler.output import write_text
        check_output(args, program)
        write_text(args.output, text, args.force)
