"""The arc encoding (compiler/backends/milp/arcs.py) against the step encoding and against brute force.

The arc encoding applies to programs that visit every control state at most once (the TSPTW
program); `compile_model(encoding="auto")` uses it there. Random small TSPTW instances (zero-cost
arcs, triangle violations, unreachable windows included) are compiled both ways and compared with
the best tour found by trying every order of the customers.
"""
from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from tgolc.benchmarks.tsptw.convert import PROGRAMS as TSPTW_PROGRAMS
from tgolc.benchmarks.tsptw.convert import Instance, to_gol
from tgolc.compiler.api import compile_model, load_model, load_model_text
from tgolc.compiler.backends.milp.arcform import arc_form
from tgolc.compiler.errors import UsageError
from tgolc.compiler.passes.chains import compress
from tgolc.compiler.passes.ground import ground

from tests.generators import fixed
from tests.support import ROOT


def brute_force(inst: Instance, objective: str) -> Fraction | None:
    """The best makespan (return time) or travel cost over every order of the customers."""
    best = None
    a0, due = inst.window(0)
    for order in itertools.permutations(range(1, inst.nodes)):
        t, cost, here, ok = a0, Fraction(0), 0, True
        for c in order:
            a, b = inst.window(c)
            t = max(t + inst.d(here, c), a)
            cost += inst.d(here, c)
            if t > b:
                ok = False
                break
            here = c
        t, cost = t + inst.d(here, 0), cost + inst.d(here, 0)
        if ok and t <= due:
            value = t if objective == "makespan" else cost
            best = value if best is None or value < best else best
    return best


@st.composite
def instances(draw):
    n = draw(st.integers(2, 5))  # customers
    dist = [[str(0 if i == j else draw(st.integers(0, 12))) for j in range(n + 1)] for i in range(n + 1)]
    windows = [("0", str(draw(st.integers(30, 80))))]
    for _ in range(n):
        a = draw(st.integers(0, 40))
        windows.append((str(a), str(a + draw(st.integers(0, 40)))))
    return Instance("random", tuple(map(tuple, dist)), tuple(windows))


def _model(inst: Instance, program: str = "compact"):
    return load_model_text(to_gol(inst, TSPTW_PROGRAMS[program]), "random_tsptw.gol")


@fixed(20)
@given(instances(), st.sampled_from(["makespan", "travel_time"]), st.sampled_from(["compact", "standard"]))
def test_arcs_steps_and_brute_force_agree_on_random_tsptw(inst, objective, program):
    model = _model(inst, program)
    assert arc_form(compress(ground(model))) is None
    spec = "makespan" if objective == "makespan" else "minimize cost"
    truth = brute_force(inst, objective)
    for encoding in ("arcs", "steps"):
        r = compile_model(model, objective=spec, encoding=encoding, text=to_gol(inst, TSPTW_PROGRAMS[program]))
        if truth is None:
            assert r.status == "infeasible" and r.provably_bounded, (encoding, r.message)
            continue
        assert r.status == "optimal" and r.objective == truth, (encoding, r.status, r.objective, truth)
        assert r.check.valid
        assert (r.stats.get("encoding") == "arcs") == (encoding == "arcs")


def test_auto_uses_arcs_for_tsptw_and_steps_for_coffee():
    tsptw = Instance("tiny", (("0", "3", "4"), ("3", "0", "2"), ("4", "2", "0")), (("0", "50"), ("2", "9"), ("5", "20")))
    r = compile_model(_model(tsptw))
    assert r.stats["encoding"] == "arcs" and r.status == "optimal" and r.objective == brute_force(tsptw, "makespan")
    coffee = load_model(ROOT / "examples" / "coffee.gol")
    assert "reached through several" in arc_form(compress(ground(coffee)))
    r = compile_model(coffee)
    assert r.stats["encoding"] == "steps" and r.objective == 155
    with pytest.raises(UsageError, match="does not apply"):
        compile_model(coffee, encoding="arcs")


_GO = "action go(t);\naction wait(t);\naction stop(t);\n"
_COST = "fluent cost: number { initially 1; = %s after go(t); }\n"


@pytest.mark.parametrize("text, why", [
    (_COST % "cost + 3" + _GO + "main { go(1); go(now + 1) }", None),  # a constant step: the objective's sums
    (_COST % "2 * cost" + _GO + "main { go(1); go(now + 1) }", "the numeric fluent cost changes by more than a constant"),
    (_COST % "5" + _GO + "main { go(1); go(now + 1) }", "the numeric fluent cost changes by more than a constant"),
    (_COST % "cost + 3" + _GO + "main { go(1); ?(cost <= 5); go(now + 1) }", "a test or time reads a numeric fluent"),
    ("fluent done { true after go(t); }\n" + _GO + "main { { go(1) | wait(1) }; ?(not done); stop(now + 1) }",
     "the test `not done` needs the order of the edges"),
    ("fluent open { initially true; false after go(t); }\n" + _GO + "main { { go(1) | wait(1) }; ?(open); stop(now + 1) }",
     None),  # simplified away: the test passes only after wait, which the choice decides
    (_GO + "main { while true do go(now + 1) endwhile }", "some cycle of the program passes no once-edge"),
])
def test_the_arc_analysis_says_why_it_does_not_apply(text, why):
    """Each reason the arc analysis (`arcs._arc_analysis`) gives, and two programs it accepts: a numeric
    fluent stepped by a constant, and a literal decided by the choice before it."""
    found = arc_form(compress(ground(load_model_text(text, "arcs_form.gol"))))
    assert found == why if why is None else found is not None and found.startswith(why), found


def test_a_cycle_of_zero_cost_arcs_is_not_a_tour():
    """c1 and c2 are at distance 0 from each other: without order rows they could form a subtour of
    their own while the robot serves only c3; their windows leave room for every order."""
    d = (("0", "5", "5", "5"), ("5", "0", "0", "7"), ("5", "0", "0", "7"), ("5", "7", "7", "0"))
    inst = Instance("zero", d, (("0", "100"), ("0", "60"), ("0", "60"), ("0", "60")))
    r = compile_model(_model(inst), encoding="arcs")
    assert r.status == "optimal" and r.objective == brute_force(inst, "makespan") == 17
    visited = [a.args[1] for a in r.schedule.actions]
    assert sorted(visited) == ["c1", "c2", "c3", "depot"]


def test_a_horizon_bounds_the_actions_of_the_arc_model():
    inst = Instance("tiny", (("0", "3", "4"), ("3", "0", "2"), ("4", "2", "0")), (("0", "50"), ("0", "50"), ("0", "50")))
    r = compile_model(_model(inst), horizon=2, encoding="arcs")
    assert r.status == "infeasible" and not r.provably_bounded  # three visits are needed
    r = compile_model(_model(inst), horizon=3, encoding="arcs")
    assert r.status == "optimal" and r.provably_bounded


def test_the_encoding_option_of_tgolc_compile(tmp_path):
    from tests.support import run_cli
    tsptw = tmp_path / "tiny.gol"
    inst = Instance("tiny", (("0", "3", "4"), ("3", "0", "2"), ("4", "2", "0")), (("0", "50"), ("2", "9"), ("5", "20")))
    tsptw.write_text(to_gol(inst, TSPTW_PROGRAMS["compact"]))
    for encoding, shape in (("auto", "arc encoding"), ("arcs", "arc encoding"), ("steps", "3 steps")):
        run = run_cli("compile", str(tsptw), "--encoding", encoding)
        assert run.status == 0 and f"model: {shape}" in run.out and "optimal: makespan = 9 " in run.out, run
    run = run_cli("compile", str(ROOT / "examples" / "coffee.gol"), "--encoding", "arcs")
    assert run.status == 2 and "the arc encoding does not apply" in run.err, run


def test_order_rows_stay_unless_a_wait_is_proven_far_above_the_tolerances():
    """An edge went without its MTZ order row when the time-bound LP's float wait was above 1e-9: a wait of
    1e-8, or one the LP's floats overstate, does not cut a cycle in a MILP whose rows may slip by 1e-6. The
    row is left out only for a wait proven exactly (`proven_wait`) and far above that (WAIT_MARGIN)."""
    from tgolc.compiler.backends.milp.arcs import ArcEncoder, encode_arcs
    from tgolc.compiler.result import Objective

    def arcs_of(c1_c2: str):
        d = (("0", "5", "5", "5"), ("5", "0", c1_c2, "7"), ("5", c1_c2, "0", "7"), ("5", "7", "7", "0"))
        inst = Instance("tiny", d, (("0", "100"), ("0", "60"), ("0", "60"), ("0", "60")))
        return inst, compress(ground(_model(inst)))

    inst, aut = arcs_of("1/100000000")
    enc = ArcEncoder(aut, Objective.of(None))
    model = enc.build()
    assert any(name.startswith("u[") for name in model.names)
    tiny = [e for n in aut.nodes for e in n.acts if 0 < enc.proven_wait(e) < Fraction(1, 1000)]
    assert tiny and all(enc.times[e.eid].wait > 1e-9 for e in tiny)  # the float bound the old test trusted
    r = compile_model(_model(inst), encoding="arcs")
    assert r.status == "optimal" and r.objective == brute_force(inst, "makespan")
    _, aut = arcs_of("1")  # every wait proven at least 1: the time rows cut every cycle, no order rows
    assert not any(name.startswith("u[") for name in encode_arcs(aut, Objective.of(None)).names)


def _start_of(inst: Instance, program: str = "standard"):
    """The arc model of the instance (makespan) and the tour of its MIP start (compiler/backends/milp/start.py)."""
    from tgolc.compiler.backends.milp.arcs import encode_arcs
    from tgolc.compiler.pipeline import Objective

    model = _model(inst, program)
    m = encode_arcs(compress(ground(model)), Objective.word("makespan"))
    if m.start is None:
        return m, None
    values = np.zeros(len(m.names))
    values[list(m.start)] = list(m.start.values())
    return m, [str(a.args[1]) for a in m.decode(values) if a.name in ("travel", "visit")]


def _start_is_feasible(m) -> bool:
    """HiGHS's LP with the start's selectors fixed: the continuous columns can complete it."""
    import highspy
    from tgolc.compiler.backends.milp.backend import _highs_lp

    lp = _highs_lp(m)
    for col, v in m.start.items():
        lp.col_lower_[col] = lp.col_upper_[col] = v
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.passModel(lp)
    h.run()
    return h.getModelStatus() == highspy.HighsModelStatus.kOptimal


def test_the_mip_start_is_the_as_soon_as_possible_tour_and_completes_to_a_solution(monkeypatch):
    """c2 is reachable first (at 3), but from there c1 (window closing at 4) is not, and after c3 (at 7)
    no edge that makes visited(c1) can still be taken: that path is cut, and the first path found
    serves c1 at 4, c2 at 6, c3 at 10, home at 19. The branch and bound that follows it for the makespan
    (start.IMPROVE_STEPS) finds c1 at 4, c3 at 9, c2 at 13, home at 16: the optimum, the start given."""
    from tgolc.compiler.backends.milp import start

    d = (("0", "4", "3", "9"), ("4", "0", "2", "5"), ("3", "2", "0", "4"), ("9", "5", "4", "0"))
    inst = Instance("starts", d, (("0", "100"), ("0", "4"), ("0", "30"), ("0", "30")))
    m, tour = _start_of(inst)
    assert tour == ["c1", "c3", "c2", "depot"] and brute_force(inst, "makespan") == 16
    assert _start_is_feasible(m)
    monkeypatch.setattr(start, "IMPROVE_STEPS", 0)
    m, tour = _start_of(inst)
    assert tour == ["c1", "c2", "c3", "depot"]
    assert _start_is_feasible(m)


def test_the_discrepancy_search_finds_a_start_where_the_depth_first_search_gave_up(monkeypatch):
    """With no budget for the depth-first search (its share 0: it gives up at once), the limited
    discrepancy search finds the start. c2 is the earliest move (at 3), but every way on from it is cut
    (c1's window), so the path takes c1, the second move: one discrepancy, found with k = 1; without
    improvement it is the depth-first search's own first path."""
    from tgolc.compiler.backends.milp import start

    d = (("0", "4", "3", "9"), ("4", "0", "2", "5"), ("3", "2", "0", "4"), ("9", "5", "4", "0"))
    inst = Instance("starts", d, (("0", "100"), ("0", "4"), ("0", "30"), ("0", "30")))
    monkeypatch.setattr(start, "IMPROVE_STEPS", 0)
    monkeypatch.setattr(start, "DFS_SHARE", 0.0)
    m, tour = _start_of(inst)
    assert tour == ["c1", "c2", "c3", "depot"]
    assert _start_is_feasible(m)


@fixed(20)
@given(instances(), st.sampled_from(["compact", "standard"]))
def test_every_mip_start_is_a_tour_the_program_allows(inst, program):
    m, tour = _start_of(inst, program)
    if tour is None:
        return
    assert sorted(tour) == sorted(["depot"] + [f"c{i}" for i in range(1, inst.nodes)])
    assert _start_is_feasible(m)
    t, here = inst.window(0)[0], 0
    for name in tour:  # the tour keeps every window (waiting allowed) and is back by the due time
        j = 0 if name == "depot" else int(name[1:])
        t = max(t + inst.d(here, j), inst.window(j)[0] if j else t)
        assert t <= inst.window(j)[1]
        here = j


@st.composite
def fractional_instances(draw):
    """Instances whose distances and windows are fractions (rc_205.2's decimals), so that the model's
    sums are not all whole numbers."""
    n = draw(st.integers(2, 4))
    num = st.integers(0, 90).map(lambda k: f"{k}/7")
    dist = [[("0" if i == j else draw(num)) for j in range(n + 1)] for i in range(n + 1)]
    windows = [("0", str(draw(st.integers(30, 80))))]
    for _ in range(n):
        a = draw(st.integers(0, 40))
        windows.append((f"{a}/3", f"{a + draw(st.integers(0, 40))}/3"))
    return Instance("fractional", tuple(map(tuple, dist)), tuple(windows))


@fixed(20)
@given(st.one_of(instances(), fractional_instances()), st.sampled_from(["compact", "standard"]), st.booleans())
def test_the_one_pass_columns_are_those_of_the_two_substitutions(inst, program, exact):
    """ArcEncoder.lin substitutes an edge's slack and maps its symbols to columns in one pass over the
    column forms (ArcEncoder.forms): the same coefficients and constant, in the same order (a big-M's
    float sum over them depends on it), as substituting the slack into the expression and mapping each
    symbol of the result (ArcEncoder.columns), on every guard conjunct and time of every edge."""
    from tgolc.compiler.backends.milp.arcs import ArcEncoder, _substituted
    from tgolc.compiler.passes.timebounds import conjuncts
    from tgolc.compiler.result import Objective

    aut = compress(ground(_model(inst, program)))
    enc = ArcEncoder(aut, Objective.of(None), exact=exact)
    model = enc.build()
    compared = 0
    for cols in model.edge_cols.values():
        for e, _ in cols:
            for lin in [c.lin for c in conjuncts(e.guard)] + ([e.time] if hasattr(e, "time") else []):
                one = enc.lin(lin, e)
                two = enc.columns(_substituted(enc.at_start(lin, e), enc.slack(e)), e)
                assert list(one[0].items()) == list(two[0].items()) and one[1] == two[1], (lin, one, two)
                assert all(type(c) is type(d) for c, d in zip(one[0].values(), two[0].values()))
                compared += 1
    assert compared


@fixed(300, scaled=False)  # no solver: a few milliseconds for all
@given(st.integers(2, 8).flatmap(lambda n: st.tuples(
    st.just(n), st.lists(st.sets(st.integers(0, n - 1), max_size=2), min_size=n, max_size=n),
    st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=12))))
def test_exclusive_groups_put_each_edge_in_the_first_group_it_is_exclusive_with(case):
    """encode.exclusive_groups (one big-M row per group, arcs.py and encode.py) against its definition:
    an edge joins the first group none of whose edges reaches it or is reached from it."""
    from types import SimpleNamespace

    from tgolc.compiler.backends.milp.encode import exclusive_groups

    n, reach, pairs = case
    after = {i: reach[i] | {i} for i in range(n)}  # a state reaches itself (encode.reachable)
    uses = [(SimpleNamespace(src=s, dst=d), [k]) for k, (s, d) in enumerate(pairs)]
    expected: list[list] = []
    for e, ys in uses:
        for g in expected:
            if all(e.src not in after[f.dst] and f.src not in after[e.dst] for f, _ in g):
                g.append((e, ys))
                break
        else:
            expected.append([(e, ys)])
    assert [[ys for _, ys in g] for g in exclusive_groups(uses, after)] == [[ys for _, ys in g] for g in expected]
