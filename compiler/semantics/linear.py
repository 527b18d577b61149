"""Exact linear expressions with rational coefficients over hashable unknowns: the interpreter's
constraint-store variables (ints) and the compiler's symbols (now, registers, numeric fluents)."""
from __future__ import annotations

from fractions import Fraction


class Lin:
    """sum(coeff * x_i) + const, immutable and hashable. Unknowns are any hashable keys."""

    __slots__ = ("coeffs", "const", "_hash")

    def __init__(self, coeffs: dict | None = None, const: Fraction | int = 0):
        self.coeffs = {k: v for k, v in (coeffs or {}).items() if v != 0}
        self.const = Fraction(const)
        self._hash = None

    @staticmethod
    def num(value) -> Lin:
        return Lin(None, Fraction(value))

    @staticmethod
    def var(index) -> Lin:
        return Lin({index: Fraction(1)})

    @property
    def is_const(self) -> bool:
        return not self.coeffs

    def __add__(self, other: Lin) -> Lin:
        coeffs = dict(self.coeffs)
        for k, v in other.coeffs.items():
            coeffs[k] = coeffs.get(k, Fraction(0)) + v
        return Lin(coeffs, self.const + other.const)

    def __neg__(self) -> Lin:
        return Lin({k: -v for k, v in self.coeffs.items()}, -self.const)

    def __sub__(self, other: Lin) -> Lin:
        return self + (-other)

    def scale(self, c: Fraction) -> Lin:
        return Lin({k: v * c for k, v in self.coeffs.items()}, self.const * c)

    def substitute(self, values: dict[int, Fraction]) -> Lin:
        out = Lin(None, self.const)
        for k, v in self.coeffs.items():
            out = out + (Lin.num(values[k] * v) if k in values else Lin({k: v}))
        return out

    def __eq__(self, other) -> bool:
        return isinstance(other, Lin) and self.const == other.const and self.coeffs == other.coeffs

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash((self.const, frozenset(self.coeffs.items())))
        return self._hash

    def __repr__(self) -> str:
        if self.is_const:
            return str(self.const)
        terms = [f"{v}*{k}" for k, v in self.coeffs.items()]
        return " + ".join(terms) + (f" + {self.const}" if self.const else "")


# A constraint is (lin, op) meaning `lin op 0`, op in <= < = != (>= and > are normalised away).
Constraint = tuple[Lin, str]

_FLIP = {">=": "<=", ">": "<"}
_TEST = {"<=": lambda v: v <= 0, "<": lambda v: v < 0, "=": lambda v: v == 0, "!=": lambda v: v != 0}


def constraint(left: Lin, op: str, right: Lin) -> Constraint:
    """left op right as a normalised constraint."""
    if op in _FLIP:
        return (right - left, _FLIP[op])
    return (left - right, op)


def ground_truth(c: Constraint) -> bool | None:
    """True or False for a constraint without unknowns, None otherwise."""
    lin, op = c
    return _TEST[op](lin.const) if lin.is_const else None


def satisfied(c: Constraint, values: dict[int, Fraction]) -> bool:
    lin, op = c
    return _TEST[op](lin.substitute(values).const)
