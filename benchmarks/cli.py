"""`tgolc bench SUITE...`: the benchmark runner as a subcommand of the tgolc command line.

The CLI wires it with one line (compiler/cli.py builds the subparsers):

    from tgolc.benchmarks.cli import add_parser; add_parser(sub)

`tgolc bench` then takes exactly the options of `python -m tgolc.benchmarks` (benchmarks/run.py).
"""
from __future__ import annotations


def add_parser(subparsers):
    """Add the `bench` subcommand to an argparse subparsers object; returns the new parser."""
    from tgolc.benchmarks import run

    p = subparsers.add_parser("bench", help="run benchmark suites (paper, coffee-scaling, tsptw, reference)",
                              description=run.__doc__.splitlines()[0])
    run.parser(p)
    p.set_defaults(run=_bench)
    return p


def _bench(args) -> int:
    from tgolc.benchmarks import run
    return run.run(args)
