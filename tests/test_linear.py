"""The exact linear expressions of compiler/semantics/linear.py against plain dictionaries of
Fractions: every operation gives the same expression, zero coefficients dropped, every coefficient
and constant a Fraction, and `combine` the same Lin (coefficients in the same order) as adding the
scaled terms one after the other (`replace`: combine over every term, the Lin itself when nothing
is replaced)."""
from __future__ import annotations

from fractions import Fraction

from hypothesis import given
from hypothesis import strategies as st
from tgolc.compiler.semantics.linear import Lin, _whole, combine, replace, whole_int

KEYS = st.sampled_from(["x", "y", "z", ("fl", "f", ()), 3])
# small whole numbers come from a table of shared Fractions (linear._WHOLE): its edges and beyond
EDGES = st.sampled_from([1023, 1024, 1025, 2049, -1023, -1024, -1025, -2049, 10**12])
NUMS = st.one_of(st.integers(-5, 5), st.fractions(max_denominator=7).filter(lambda f: abs(f) < 10), EDGES)
COEFFS = st.dictionaries(KEYS, NUMS, max_size=4)
LINS = st.builds(Lin, COEFFS, NUMS)


def _plain(lin: Lin) -> tuple[dict, Fraction]:
    return dict(lin.coeffs), lin.const


def _exact(lin: Lin) -> None:
    assert type(lin.const) is Fraction
    assert all(type(v) is Fraction and v != 0 for v in lin.coeffs.values())


def _sum(a: dict, b: dict, sign: int = 1) -> dict:
    out = {k: Fraction(v) for k, v in a.items()}
    for k, v in b.items():
        out[k] = out.get(k, Fraction(0)) + sign * v
    return {k: v for k, v in out.items() if v != 0}


@given(LINS, LINS)
def test_sums_and_differences(a, b):
    for got, sign in ((a + b, 1), (a - b, -1)):
        _exact(got)
        assert got.coeffs == _sum(a.coeffs, b.coeffs, sign)
        assert got.const == a.const + sign * b.const
    assert a - a == Lin.num(0) and (a + b) - b == a and (-a).scale(Fraction(-1)) == a


@given(LINS, NUMS)
def test_scaling(a, c):
    got = a.scale(Fraction(c))
    _exact(got)
    assert got.coeffs == {k: v * c for k, v in a.coeffs.items() if v * c != 0}
    assert got.const == a.const * c


@given(LINS, st.dictionaries(KEYS, NUMS, max_size=3))
def test_substitution(a, values):
    got = a.substitute(values)
    _exact(got)
    assert got.coeffs == {k: v for k, v in a.coeffs.items() if k not in values}
    assert got.const == a.const + sum((v * values[k] for k, v in a.coeffs.items() if k in values), Fraction(0))


@given(NUMS, st.lists(st.tuples(LINS, NUMS), max_size=5))
def test_combine_is_the_sum_of_the_scaled_terms(const, terms):
    expected = Lin.num(const)
    for lin, c in terms:
        expected = expected + lin.scale(Fraction(c))
    got = combine(const, terms)
    _exact(got)
    assert got == expected and list(got.coeffs) == list(expected.coeffs)


@given(LINS, st.dictionaries(KEYS, LINS, max_size=3))
def test_replace_is_combine_over_every_term(a, values):
    expected = combine(a.const, [(values.get(s, Lin.var(s)), c) for s, c in a.coeffs.items()])
    got = replace(a, values.get)
    _exact(got)
    assert got == expected and list(got.coeffs) == list(expected.coeffs)
    if values.keys().isdisjoint(a.coeffs):
        assert got is a  # nothing to replace: no new Lin


def test_whole_and_fractional_numbers_stay_exact():
    third, two = Fraction(1, 3), Fraction(2)
    got = combine(Fraction(1, 2), [(Lin({"x": two}, third), third), (Lin({"x": 1}, 1), Fraction(-2, 3))])
    _exact(got)
    assert got.coeffs == {}  # 2/3 x - 2/3 x: dropped
    assert got.const == Fraction(1, 2) + Fraction(1, 9) - Fraction(2, 3)


def test_integer_coefficients_are_fractions_so_that_division_stays_exact():
    lin = Lin({"x": 1, "y": -2}, 3)
    _exact(lin)
    assert lin.scale(-1 / lin.coeffs["x"]).coeffs == {"x": -1, "y": 2}
    assert type(lin.scale(-1 / lin.coeffs["x"]).coeffs["y"]) is Fraction


def test_whole_numbers_at_the_edges_of_the_table_are_exact():
    for n in (-1026, -1025, -1024, -1, 0, 1, 1024, 1025, 1026):
        for lin in (Lin.num(n), Lin.num(n - 1) + Lin.num(1), Lin.num(n + 1) - Lin.num(1), -Lin.num(-n),
                    combine(0, [(Lin.num(1), n)]), Lin({"x": n}, n) - Lin({"x": n}, 0)):
            _exact(lin)
            assert lin.const == n


@given(LINS)
def test_a_hash_is_that_of_its_constant_and_coefficients(a):
    # whole numbers are hashed as ints (the same numeric hash): a Lin hashes as its plain form, whichever
    # path made its Fractions (shared ones from the table or parsed ones)
    assert hash(a) == hash((a.const, frozenset(a.coeffs.items())))
    assert hash(Lin(dict(a.coeffs), a.const)) == hash(a)


@given(NUMS)
def test_whole_int_is_the_value_of_a_whole_number(x):
    f = Fraction(x)
    expected = f.numerator if f.denominator == 1 else None
    assert whole_int(f) == expected
    if expected is not None:
        assert whole_int(_whole(expected)) == expected  # the table's shared Fraction, found by identity
