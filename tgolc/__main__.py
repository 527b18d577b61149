"""`python -m tgolc`: the `tgolc` command line."""
from tgolc.compiler.cli import run

run()
