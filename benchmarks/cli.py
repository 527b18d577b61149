"""`tgolc bench SUITE...`: the benchmark runner as a subcommand of the tgolc command line.

The CLI lists it with one line (compiler/cli.py builds the subparsers):

    from tgolc.benchmarks.cli import add_parser; add_parser(sub)

and hands `tgolc bench ARGS` to `main(ARGS)`, which takes exactly the options of
`python -m tgolc.benchmarks` (benchmarks/run.py). The benchmark modules are imported only then,
so that no other command pays for them.
"""
from __future__ import annotations

import argparse

HELP = "run benchmark suites (paper, coffee-scaling, tsptw, reference); tgolc bench --help for the options"


def add_parser(subparsers):
    """Add the `bench` subcommand to an argparse subparsers object (for the list of commands); returns it."""
    p = subparsers.add_parser("bench", help=HELP, add_help=False)
    p.set_defaults(run=lambda args: main([]))
    return p


def main(argv: list[str]) -> int:
    from tgolc.benchmarks import run

    p = argparse.ArgumentParser(prog="tgolc bench", description=run.__doc__.splitlines()[0])
    return run.run(run.parser(p).parse_args(argv))
