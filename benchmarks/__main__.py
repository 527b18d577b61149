"""`python -m tgolc.benchmarks SUITE...`: see benchmarks/run.py and benchmarks/README.md."""
import sys

from tgolc.benchmarks.run import main

sys.exit(main())
