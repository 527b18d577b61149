"""Peers of tgolc in the benchmarks, run side by side with it in one run (benchmarks/README.md, "Peers").

prolog/           the paper's interpreter ported to SWI-Prolog (golog.pl), the coffee robot of its
                  Section 6.1 (coffee.pl), the paper's instance (paper_coffee.pl), a harness (run.pl)
coffee_facts.py   a generated coffee instance (.gol) as the Prolog domain's facts
interpreters.py   `tgolc interpret` against `swipl` on the same coffee instances
cpsat_tsptw.py    a plain OR-Tools CP-SAT TSPTW model; standalone, never imported by tgolc
tsptw.py          `tgolc` (convert, compile, check) against the CP-SAT model on TSPTW instances
common.py         subprocess timing, the machine and its load, Markdown tables, --out
"""
