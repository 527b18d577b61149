"""The words of the language that cannot name anything (the parser refuses them where they are declared,
the resolver where they are used)."""
from __future__ import annotations

KEYWORDS = frozenset(
    "include sort relation function fluent action exogenous proc endproc main initially minimize maximize poss after "
    "when true false if then else endif while do endwhile pi nil prioritized_interrupts some all not and or implies iff now start "
    "number real time".split())
