"""`python -m tgolc`: the `tgolc` command line."""
import sys

from tgolc.compiler.cli import main

sys.exit(main())
