"""Exact linear expressions with rational coefficients over hashable unknowns: the interpreter's
constraint-store variables (ints) and the compiler's symbols (now, registers, numeric fluents)."""
from __future__ import annotations

from fractions import Fraction

# Whole numbers are the common case (TSPTW's distances, coffee's times, coefficients +-1): their sum,
# difference, product and negation built directly, without Fraction's generic operator dispatch and
# gcd, and the small ones taken from a table of shared Fractions instead of constructed (a Fraction
# operation costs microseconds, a table look-up a tenth of that; Fractions are immutable, and the
# results are the same Fractions, equal and of the same type, whichever path made them).
_SMALL = 1024
_WHOLE = tuple(map(Fraction, range(-_SMALL, _SMALL + 1)))  # _WHOLE[n + _SMALL] == Fraction(n)
_ZERO = _WHOLE[_SMALL]
_ONE = _WHOLE[_SMALL + 1]
_MINUS_ONE = _WHOLE[_SMALL - 1]
# id of a shared Fraction -> its int: the value of a shared one by a look-up (numerator and denominator are
# properties, Python calls); the table keeps them alive, so no other object has their ids
_WHOLE_INT = {id(f): n for n, f in zip(range(-_SMALL, _SMALL + 1), _WHOLE)}


def _whole(n: int) -> Fraction:
    return _WHOLE[n + _SMALL] if -_SMALL <= n <= _SMALL else Fraction(n)


def whole_int(a: Fraction) -> int | None:
    """a as an int when it is a whole number, else None."""
    n = _WHOLE_INT.get(id(a))
    if n is not None:
        return n
    return a.numerator if a.denominator == 1 else None


def _fraction(x) -> Fraction:
    if type(x) is Fraction:
        return x
    if type(x) is int:
        return _whole(x)
    return Fraction(x)


def _plus(a: Fraction, b: Fraction) -> Fraction:
    x, y = _WHOLE_INT.get(id(a)), _WHOLE_INT.get(id(b))
    if x is not None and y is not None:
        return _whole(x + y)
    if a.denominator == 1 == b.denominator:
        return _whole(a.numerator + b.numerator)
    return a + b


def _minus(a: Fraction, b: Fraction) -> Fraction:
    x, y = _WHOLE_INT.get(id(a)), _WHOLE_INT.get(id(b))
    if x is not None and y is not None:
        return _whole(x - y)
    if a.denominator == 1 == b.denominator:
        return _whole(a.numerator - b.numerator)
    return a - b


def _times(a: Fraction, b: Fraction) -> Fraction:
    if b is _ONE:
        return a
    if a is _ONE:
        return b
    if a.denominator == 1 == b.denominator:
        return _whole(a.numerator * b.numerator)
    return a * b


def _neg(a: Fraction) -> Fraction:
    x = _WHOLE_INT.get(id(a))
    if x is not None:
        return _WHOLE[_SMALL - x]
    return _whole(-a.numerator) if a.denominator == 1 else -a


# the same, for code that sums exact coefficients itself (the arc encoder's column forms, arcs.py)
plus, times, neg, ZERO, ONE = _plus, _times, _neg, _ZERO, _ONE


class Lin:
    """sum(coeff * x_i) + const, immutable and hashable. Unknowns are any hashable keys.

    `coeffs` has no zero coefficient and is never changed after construction (so Lins built from
    others may share it); the constructor makes every coefficient a Fraction (`Lin({x: 1})` has the
    coefficient Fraction(1), so that dividing by it stays exact). The operations below build their
    result directly (`_make`) instead of through the checking constructor, and return an operand
    itself when the result equals it: grounding and chain compression build hundreds of thousands."""

    __slots__ = ("coeffs", "const", "_hash")

    def __init__(self, coeffs: dict | None = None, const: Fraction | int = 0):
        self.coeffs = {k: _fraction(v) for k, v in coeffs.items() if v != 0} if coeffs else {}
        self.const = _fraction(const)
        self._hash = None

    @classmethod
    def _make(cls, coeffs: dict, const: Fraction) -> Lin:
        """A Lin from coefficients known to be non-zero and a Fraction constant (not checked)."""
        out = object.__new__(cls)
        out.coeffs, out.const, out._hash = coeffs, const, None
        return out

    @staticmethod
    def num(value) -> Lin:
        return Lin._make({}, _fraction(value))

    @staticmethod
    def var(index) -> Lin:
        return Lin._make({index: _ONE}, _ZERO)

    @property
    def is_const(self) -> bool:
        return not self.coeffs

    def __add__(self, other: Lin) -> Lin:
        if not other.coeffs:
            return Lin._make(self.coeffs, _plus(self.const, other.const)) if other.const else self
        if not self.coeffs and not self.const:
            return other
        coeffs = dict(self.coeffs)
        _accumulate(coeffs, other.coeffs)
        return Lin._make(coeffs, _plus(self.const, other.const))

    def __neg__(self) -> Lin:
        return Lin._make({k: _neg(v) for k, v in self.coeffs.items()}, _neg(self.const))

    def __sub__(self, other: Lin) -> Lin:
        if not other.coeffs:
            return Lin._make(self.coeffs, _minus(self.const, other.const)) if other.const else self
        coeffs = dict(self.coeffs)
        _accumulate(coeffs, other.coeffs, negate=True)
        return Lin._make(coeffs, _minus(self.const, other.const))

    def scale(self, c: Fraction) -> Lin:
        if c == 1:
            return self
        if c == 0:
            return Lin._make({}, _ZERO)
        return Lin._make({k: v * c for k, v in self.coeffs.items()}, _fraction(self.const * c))

    def substitute(self, values: dict[int, Fraction]) -> Lin:
        const, coeffs = self.const, {}
        for k, v in self.coeffs.items():
            if k in values:
                const = const + _fraction(values[k] * v)
            else:
                coeffs[k] = v
        return Lin._make(coeffs, const)

    def __eq__(self, other) -> bool:
        if self is other:
            return True
        return isinstance(other, Lin) and self.coeffs == other.coeffs and self.const == other.const

    def __hash__(self) -> int:
        if self._hash is None:  # hash((const, frozenset(coeffs.items()))), a whole number hashed as its int (equal)
            self._hash = hash((_hashable(self.const), frozenset((k, _hashable(v)) for k, v in self.coeffs.items())))
        return self._hash

    def __repr__(self) -> str:
        if self.is_const:
            return str(self.const)
        terms = [f"{v}*{k}" for k, v in self.coeffs.items()]
        return " + ".join(terms) + (f" + {self.const}" if self.const else "")


def _hashable(a: Fraction):
    """a, or its int when it is whole: the same hash (Python's numeric hash) without Fraction's modular inverse."""
    n = whole_int(a)
    return a if n is None else n


def _accumulate(coeffs: dict, more: dict, negate: bool = False) -> None:
    """coeffs += more (negate: -= more) in place, dropping the keys whose sum is zero."""
    get = coeffs.get
    for k, v in more.items():
        old = get(k)
        if old is None:
            coeffs[k] = _neg(v) if negate else v
            continue
        total = _minus(old, v) if negate else _plus(old, v)
        if total:
            coeffs[k] = total
        else:
            del coeffs[k]


def combine(const, terms) -> Lin:
    """const + sum(c * lin for lin, c in terms), in one pass: the same Lin, coefficients in the same
    order, as adding the scaled terms one after the other."""
    coeffs: dict = {}
    total = _fraction(const)
    for lin, c in terms:
        _add_scaled(coeffs, lin, c)
        if lin.const and c:
            total = _plus(total, _times(lin.const, _fraction(c)))
    return Lin._make(coeffs, total)


def _add_scaled(coeffs: dict, lin: Lin, c) -> None:
    """coeffs += c * lin.coeffs in place."""
    if c is _ONE or c == 1:
        _accumulate(coeffs, lin.coeffs)
    elif c is _MINUS_ONE or c == -1:
        _accumulate(coeffs, lin.coeffs, negate=True)
    elif c:
        c = _fraction(c)
        _accumulate(coeffs, {k: _times(v, c) for k, v in lin.coeffs.items()})


def replace(lin: Lin, value_of) -> Lin:
    """lin with every unknown x for which value_of(x) is a Lin replaced by that Lin; lin itself when
    none is (the same Lin, coefficients in the same order, as `combine` over every term)."""
    found = [value_of(s) for s in lin.coeffs]
    if found.count(None) == len(found):
        return lin
    coeffs: dict = {}
    total = lin.const
    for (s, c), v in zip(lin.coeffs.items(), found):
        if v is None:
            old = coeffs.get(s)
            if old is None:
                coeffs[s] = c
            else:
                _accumulate(coeffs, {s: c})
            continue
        _add_scaled(coeffs, v, c)
        if v.const:
            total = _plus(total, _times(v.const, c))
    return Lin._make(coeffs, total)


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

