"""The constraint store (runtime/store.py): its difference graph and change of variables against z3
on the same constraints, push by push, and its chooseTimes against z3's."""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import z3
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tgolc.compiler.api import load_model
from tgolc.compiler.semantics.linear import Lin, constraint
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.retime import retime
from tgolc.runtime.store import DifferenceGraph, Store, z3_choose_times

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
COEFFS = [Fraction(1), Fraction(-1), Fraction(2), Fraction(-2), Fraction(1, 2)]
CONSTS = [Fraction(c) for c in (-7, -3, -1, 0, 1, 2, 5, 9)] + [Fraction(1, 3), Fraction(-5, 2)]
OPS = ["<=", "<=", "<=", "<", "=", "!="]


def lin_of(terms, const) -> Lin:
    out = Lin.num(const)
    for k, c in terms:
        out = out + Lin({k: c})
    return out


@st.composite
def a_constraint(draw, nvars: int):
    size = min(nvars, draw(st.sampled_from([1, 2, 2, 2, 3])))
    ks = draw(st.lists(st.integers(0, nvars - 1), min_size=size, max_size=size, unique=True))
    if size == 2 and draw(st.booleans()):  # a difference x - y + c, the common case
        c = draw(st.sampled_from(COEFFS))
        terms = [(ks[0], c), (ks[1], -c)]
    else:
        terms = [(k, draw(st.sampled_from(COEFFS))) for k in ks]
    return lin_of(terms, draw(st.sampled_from(CONSTS))), draw(st.sampled_from(OPS))


@st.composite
def a_script(draw):
    """Pushes of constraint lists and pops, over nvars unknowns."""
    nvars = draw(st.integers(2, 5))
    ops = draw(st.lists(st.one_of(st.lists(a_constraint(nvars), min_size=0, max_size=3),
                                  st.just("pop")), min_size=1, max_size=12))
    return nvars, ops


def z3_feasible(store: Store, scopes) -> bool:
    s = z3.Solver()
    s.add(*[store.z3_constraint(c) for cs in scopes for c in cs])
    return s.check() == z3.sat


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(a_script())
def test_push_and_pop_agree_with_z3(script):
    nvars, ops = script
    store = Store()
    for i in range(nvars):
        store.new_var(f"x{i}")
    scopes: list[list] = []
    for op in ops:
        if op == "pop":
            if scopes:
                scopes.pop()
                store.pop_to(store.level - 1)
            continue
        scopes.append(op)
        ok = store.push(op)
        assert ok == z3_feasible(store, scopes), scopes
        if not ok:
            scopes.pop()
            store.pop_to(store.level - 1)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(a_script(), st.lists(st.tuples(st.integers(0, 4), st.sampled_from(COEFFS), st.sampled_from(CONSTS)),
                            min_size=1, max_size=4))
def test_choose_times_agrees_with_z3(script, times):
    nvars, ops = script
    store = Store()
    for i in range(nvars):
        store.new_var(f"x{i}")
    for op in ops:
        if op != "pop" and not store.push(op):
            store.pop_to(store.level - 1)
    lins = [lin_of([(k % nvars, c)], const) for k, c, const in times]
    expected = z3_choose_times(store.solver.assertions(), lins, store.z3)
    if any(c.infimum is None for c in expected):
        return  # unbounded: both take z3's model value, which is not a property of the constraints
    got = store.choose_times(lins)
    assert [(c.value, c.attained, c.infimum) for c in got] == [(c.value, c.attained, c.infimum) for c in expected]


def test_choose_times_leaves_the_store_as_it_was():
    store = Store()
    x, y = store.new_var("x"), store.new_var("y")
    assert store.push([constraint(x, ">=", Lin.num(3)), constraint(y, ">", x)])
    level = store.level
    chosen = store.choose_times([x, y])
    assert [(c.value, c.attained, c.infimum) for c in chosen] == [(3, True, 3), (4, False, 3)]
    assert store.level == level
    assert store.feasible_with([constraint(x, "=", Lin.num(10)), constraint(y, "=", Lin.num(11))])


def test_sums_of_unknowns_become_differences():
    """`t + wait` with wait >= 0 and a window on it: the store names the sum (no general row, so
    no z3), and still answers exactly."""
    store = Store()
    t, wait = store.new_var("t"), store.new_var("wait")
    assert store.push([constraint(t, ">=", Lin.num(1))])
    when = t + wait + Lin.num(10)
    assert store.push([constraint(wait, ">=", Lin.num(0)), constraint(Lin.num(140), "<=", when),
                       constraint(when, "<=", Lin.num(160))])
    assert store.node_form(when) is not None  # decided by the graph alone
    chosen = store.choose_times([t, t + wait])
    assert [c.value for c in chosen] == [1, 130]
    assert not store.feasible_with([constraint(t + wait, ">", Lin.num(150))])


def test_general_rows_go_to_z3_and_leave_with_their_scope():
    store = Store()
    x, y = store.new_var("x"), store.new_var("y")
    assert store.push([constraint(x, ">=", Lin.num(0)), constraint(y, ">=", Lin.num(0))])
    assert store.node_form(x) is not None
    assert store.push([constraint(x + y, "<=", Lin.num(4))])
    assert store.node_form(x) is None  # a sum of two unknowns that are both nodes: a general row
    assert not store.feasible_with([constraint(y, ">=", Lin.num(5))])
    assert store.choose_times([x, y])[0].value == 0
    store.pop_to(1)
    assert store.node_form(x) is not None and store.feasible_with([constraint(y, ">=", Lin.num(5))])
    store.pop_to(0)
    assert store.node_form(x) is None  # x is in no constraint now
    assert store.push([constraint(x, ">=", Lin.num(2))]) and store.node_form(x) is not None


def test_graph_finds_a_negative_cycle_and_keeps_its_potential():
    g = DifferenceGraph()
    assert g.add(0, 1, (3, 0)) and g.add(1, 2, (-1, 0))
    assert not g.add(2, 0, (-3, 0))  # 0 -> 1 -> 2 -> 0 weighs -1
    assert g.add(2, 0, (-2, 0))  # weighs 0: feasible
    assert not g.add(0, 2, (2, -1))  # x2 - x0 < 2 and x0 - x2 <= -2: infeasible
    for u, vs in g.out.items():
        for v, w in vs:
            pu, pv = g.pi.get(u, (0, 0)), g.pi.get(v, (0, 0))
            assert pv <= (pu[0] + w[0], pu[1] + w[1])


def test_certified_lp_proves_a_fractional_optimum():
    from tgolc.runtime.lp import certified_minimum
    x, y = Lin.var(0), Lin.var(1)
    rows = [constraint(x.scale(Fraction(3)) + y, ">=", Lin.num(2)), constraint(x + y.scale(Fraction(3)), ">=", Lin.num(2))]
    least = certified_minimum(rows, x + y)
    assert least is not None and least.value == 1 and least.point == {0: Fraction(1, 2), 1: Fraction(1, 2)}
    # on a strict row's boundary the least value is not attained: not the LP's to say
    assert certified_minimum([constraint(x, ">", Lin.num(0))], x) is None
    assert certified_minimum([constraint(x, "<=", Lin.num(0))], x) is None  # unbounded below


def test_general_rows_are_timed_by_certified_lps_not_z3(monkeypatch):
    from tgolc.runtime import store as store_module

    def asked(*args, **kwargs):
        raise AssertionError("z3 was asked for chooseTimes")
    monkeypatch.setattr(store_module, "z3_choose_times", asked)
    store = Store()
    x, y = store.new_var("x"), store.new_var("y")
    assert store.push([constraint(x, ">=", Lin.num(0)), constraint(y, ">=", Lin.num(0))])
    assert store.push([constraint(x + y.scale(Fraction(2)), ">=", Lin.num(5))])
    assert [(c.value, c.attained) for c in store.choose_times([x, y])] == [(0, True), (Fraction(5, 2), True)]


def test_retiming_coffee_by_the_difference_graph_alone(monkeypatch):
    """The makespan of a known coffee sequence, and its chooseTimes, come from the store's exact
    shortest paths: neither z3's Optimize nor its solver is asked (runtime/retime.py, store.py)."""
    from tgolc.runtime import retime as retime_module
    from tgolc.runtime import store

    def asked(*args, **kwargs):
        raise AssertionError("z3 was asked")
    monkeypatch.setattr(store._Z3Mirror, "check", asked)
    monkeypatch.setattr(store, "z3_choose_times", asked)
    monkeypatch.setattr(retime_module, "_z3_bound", asked)
    model = load_model(EXAMPLES / "coffee.gol")
    first = interpret(model).executions[0]
    got = retime(model, [(a.name, tuple(map(str, a.args))) for a in first.actions], ("makespan", None), "coffee")
    assert got.objective == 165 and got.attained  # the paper's answer: mary gets hers at 165
    assert [a.time for a in got.schedule.actions] == [a.time for a in first.schedule.actions]
