"""The exact backend: the MILP's exact form solved by z3's optimiser (optimize.py). z3 is imported only
inside optimize.py's functions; compiler/backends/milp/backend.py checks that it is installed without
importing it, and lists it in its solver table (`--solver Z3`)."""
