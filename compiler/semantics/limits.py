"""tgolc's stated limits (docs/language.md, section 2.5): constants only, read by every layer.

* `MAX_NESTING`: how deeply a program may nest: statements inside statements, `not`, unary minus
  and quantifiers inside formulas, the factors of a product, ... The parser refuses a deeper
  program at the place where it passes the limit (compiler/frontend/parser.py); the command line
  runs every stage on a stack sized for it (compiler/deep_stack.py). A sum is one level however
  long: the resolver builds `t1 + t2 + ... + tn` as a balanced tree of additions.
* `MAX_PROGRAM_BYTES`, `MAX_SCHEDULE_BYTES`: the largest program file (each included file too) and
  schedule file tgolc reads. Only regular files are read (compiler/source.py `read_file`): not
  devices, FIFOs, sockets or directories.
* `MAX_COMPILED_NUMBER`: `tgolc compile` takes numbers below 10^13 in absolute value
  (compiler/backends/milp/numbers.py checks it). The interpreter and the checker are exact and take any size.
"""
from __future__ import annotations

MAX_NESTING = 5_000
# Each level of nesting is a few frames of recursion in every stage (measured: 3 to 4 in interpret,
# check and compile); `on_deep_stack` gives a thread room for this many a level, on this stack.
# Python's default (1000 frames, the main thread's 8 MiB) stops at ~200 levels.
FRAMES_PER_LEVEL = 25
STACK_BYTES = 256 * 1024 * 1024  # address space, not memory: only the pages a deep program touches are used
MAX_PROGRAM_BYTES = 16 * 2**20  # 16 MiB: a program, and each file it includes
MAX_SCHEDULE_BYTES = 64 * 2**20  # 64 MiB: a schedule file (`interpret --all -o` writes one object per execution)
MAX_COMPILED_NUMBER = 10**13  # exclusive: |c| < 10^13
LIMIT_TEXT = "10^13"
