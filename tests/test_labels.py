"""The exact search over the arc model (compiler/backends/milp/labels.py): its proofs against the MILP's
(the same compile with `exact_search=False`), against brute force on random TSPTW instances, against the
best known optima of the Dumas n20 instances; each condition under which it refuses to prove; its budget
running out (the MILP answers, from the search's best path as its start); the time limit kept.
"""
from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st
from tgolc.benchmarks.suites import DATA, best_known
from tgolc.benchmarks.tsptw.convert import PROGRAMS as TSPTW_PROGRAMS
from tgolc.benchmarks.tsptw.convert import parse, to_gol
from tgolc.compiler import pipeline
from tgolc.compiler.api import compile_file, compile_model, load_model_text
from tgolc.compiler.backends.milp import labels
from tgolc.compiler.backends.milp.arcform import ArcForm, supports
from tgolc.compiler.backends.milp.arcs import encode_arcs
from tgolc.compiler.deadline import NO_DEADLINE
from tgolc.compiler.errors import TimeLimitReached
from tgolc.compiler.result import Objective

from tests.cases import COMPILED_CASES
from tests.generators import fixed
from tests.support import ExpiresAfter
from tests.test_arcs import brute_force, instances

PROOF = "proven by the exact search over the arc model"


def _automaton(model, horizon: int | None = None):
    return pipeline.automaton(model, NO_DEADLINE, horizon=pipeline.grounding_horizon(pipeline.Options(horizon)))


def _search(model, objective: str = "makespan", horizon: int | None = None):
    """(LabelSearch or the refusal's text, the automaton)."""
    goal = Objective.word(objective)
    aut = _automaton(model, horizon)
    assert supports(aut, goal) is None
    try:
        return labels.LabelSearch(ArcForm(aut, goal), goal, horizon), aut
    except labels.Refused as e:
        return str(e), aut


def _searched(case) -> bool:
    model = pipeline.load(case.program)[0]
    aut = _automaton(model, case.horizon)
    goal = Objective.word("makespan")
    return supports(aut, goal) is None and \
        labels.refusal(ArcForm(aut, goal), goal, case.horizon) is None


SEARCHED = [c for c in COMPILED_CASES if _searched(c)]


def test_the_corpus_has_cases_the_search_proves():
    assert len(SEARCHED) >= 8, [c.id for c in SEARCHED]


@pytest.mark.parametrize("case", SEARCHED, ids=lambda c: c.id)
@pytest.mark.parametrize("objective", ["makespan", "none"])
def test_the_search_proves_what_the_milp_proves_on_the_corpus(case, objective):
    found = compile_file(case.program, horizon=case.horizon, objective=objective)
    milp = compile_file(case.program, horizon=case.horizon, objective=objective, exact_search=False)
    assert found.stats.get("proof", "").startswith(PROOF), found.message
    assert "proof" not in milp.stats
    assert found.status == milp.status, (found.message, milp.message)
    assert found.check is None or found.check.valid
    if objective == "makespan":
        assert found.objective == milp.objective == case.best_makespan
    assert found.message.split(f"; {PROOF}")[0] == milp.message


@fixed(30)
@given(instances(), st.sampled_from(["makespan", "none"]), st.sampled_from(["compact", "standard"]),
       st.sampled_from([None, 1, 3, 5, 8]))
def test_the_search_brute_force_and_the_milp_agree_on_random_tsptw(inst, objective, program, horizon):
    """Zero-cost arcs, triangle violations, unreachable windows, and horizons that cut every tour."""
    text = to_gol(inst, TSPTW_PROGRAMS[program])
    model = load_model_text(text, "random_tsptw.gol")
    found = compile_model(model, objective=objective, horizon=horizon, text=text)
    milp = compile_model(model, objective=objective, horizon=horizon, text=text, exact_search=False)
    assert found.stats.get("proof", "").startswith(PROOF), found.message
    assert found.status == milp.status, (found.message, milp.message)
    assert found.objective == milp.objective or objective == "none"
    truth = brute_force(inst, "makespan")
    if horizon is None:
        assert found.status == ("infeasible" if truth is None else "optimal")
        assert found.provably_bounded == milp.provably_bounded
        if truth is not None and objective == "makespan":
            assert found.objective == truth
    assert found.message.split(f"; {PROOF}")[0] == milp.message  # the horizon's message, the MILP's
    if found.status == "optimal":
        assert found.check.valid


def _dumas(width: int) -> list[str]:
    return [f"n20w{width}.00{i}.txt" for i in range(1, 6)]


@pytest.mark.parametrize("name", [n for w in (20, 40, 60) for n in _dumas(w)])
def test_the_search_proves_the_best_known_makespan_of_dumas_n20(name):
    known = best_known()[("dumas", name, "makespan")]
    assert known.proven
    text = to_gol(parse(DATA / "dumas" / name), TSPTW_PROGRAMS["standard"])
    r = compile_model(load_model_text(text, name), text=text)
    assert r.status == "optimal" and r.stats["proof"].startswith(PROOF), r.message
    assert r.objective == Fraction(known.value) and r.check.valid


# ---------------------------------------------------------------------------------------------------
# refusals: each condition under which the search proves nothing (and the MILP answers)
REFUSED = {  # a choice (`|`) after the first action keeps the edge of interest apart from it (no chain)
    "a register read after its edge": ("action a(t); action b(t); action c(t);\n"
                                       "main { pi x [ ?(x >= 1 and x <= 3); a(now + x); { b(now + 2 * x) | c(now + 9) } ] }",
                                       "reads"),
    "a test now >= c": ("action a(t); action b(t); action c(t);\n"
                        "main { pi s [ ?(s >= 1 and s <= 9); a(s) ]; { ?(now >= 5); b(now) | c(now + 9) } }", "now >= c"),
    "a no-wait equality with a window": ("action a(t); action b(t) poss t >= 10; action c(t);\n"
                                         "main { pi s [ ?(s >= 0 and s <= 20); a(s) ]; { pi t [ ?(t = now + 3); b(t) ] | c(now + 30) } }",
                                         "rises with now"),
    "a strict inequality": ("action a(t);\nmain { pi t [ ?(t > 3 and t <= 5); a(t) ] }", "`<`"),
    "a disequality": ("action a(t);\nmain { pi t [ ?(t != 3 and t >= 2 and t <= 5); a(t) ] }", "`!=`"),
    "an earliest time that falls as now grows": ("action a(t); action b(t); action c(t);\n"
                                                 "main { pi s [ ?(s >= 1 and s <= 5); a(s) ];\n"
                                                 "       { pi t [ ?(t >= 10 - now and t >= now); b(t) ] | c(now + 20) } }",
                                                 "falls as now grows"),
}


@pytest.mark.parametrize("why", list(REFUSED))
def test_each_condition_the_search_cannot_prove_under_is_refused(why):
    text, says = REFUSED[why]
    model = load_model_text(text, "refused.gol")
    refusal, _ = _search(model)
    assert isinstance(refusal, str) and says in refusal, refusal
    r = compile_model(model, text=text)
    assert "proof" not in r.stats and r.stats["encoding"] == "arcs", r.message
    milp = compile_model(model, text=text, exact_search=False)
    assert (r.status, r.objective, r.message) == (milp.status, milp.objective, milp.message)


@pytest.mark.parametrize("objective", ["actions", "minimize cost"])
def test_objectives_other_than_makespan_and_none_are_refused(objective):
    inst = parse(DATA / "dumas" / "n20w20.001.txt")
    text = to_gol(inst, TSPTW_PROGRAMS["standard"])
    model = load_model_text(text, "n20.gol")
    goal = pipeline.objective_for(model, objective, text=text)[1]
    aut = _automaton(model)
    assert labels.refusal(ArcForm(aut, goal), goal) is not None
    r = compile_model(model, objective=objective, text=text)
    assert "proof" not in r.stats


def test_a_no_wait_equality_without_a_window_is_proven():
    """time = now + d rises with now as fast as TIME >= NOW: an earlier label takes it earlier."""
    text = "action a(t); action b(t) poss t <= 30;\nmain { pi t [ ?(t >= 4 and t <= 20); a(t) ]; b(now + 3) }"
    model = load_model_text(text, "no_wait.gol")
    search, _ = _search(model)
    assert not isinstance(search, str), search
    r = compile_model(model, text=text)
    assert r.stats["proof"].startswith(PROOF) and r.status == "optimal" and r.objective == 7


# ---------------------------------------------------------------------------------------------------
# budgets: out of labels, the MILP answers from the search's best path; the time limit
def _n20(name: str = "n20w60.001.txt"):
    text = to_gol(parse(DATA / "dumas" / name), TSPTW_PROGRAMS["standard"])
    return load_model_text(text, name), text


def test_out_of_budget_the_milp_answers_from_the_best_path_found(monkeypatch):
    model, text = _n20()
    search, aut = _search(model)
    full = search.run()
    assert full.proven and full.labels > 20
    cut = labels.LabelSearch(search.form, Objective.word("makespan")).run(labels=full.labels // 2)
    assert not cut.proven and cut.why_stopped == "labels" and cut.path is not None and cut.value >= full.value
    milp = encode_arcs(aut, Objective.word("makespan"), start_path=cut)
    chosen = {col for col, v in milp.start.items() if v == 1.0}
    assert {col for e in cut.path for f, col in milp.edge_cols.get(e.src, []) if f is e} <= chosen
    monkeypatch.setattr(labels, "LABELS", full.labels // 2)
    r = compile_model(model, text=text)
    assert "proof" not in r.stats and r.status == "optimal" and r.objective == full.value, r.message


def test_the_search_keeps_the_time_limit(monkeypatch):
    model, _ = _n20()
    monkeypatch.setattr(labels, "CHECK_EVERY", 1)
    search, _ = _search(model)
    search.deadline = ExpiresAfter.checks(3)
    with pytest.raises(TimeLimitReached, match="searching the arc model exactly"):
        search.run()
    r = compile_model(model, deadline=ExpiresAfter.checks(10_000_000))  # the checks of every pass, plenty
    assert r.status == "optimal"


class _ExpiresInSearch(ExpiresAfter):
    """Runs out after `checks` readings by the exact search (the other passes read it freely)."""

    def check(self, phase: str) -> None:
        if phase == labels.PHASE:
            super().check(phase)


class _ExpiresAfterSearch(ExpiresAfter):
    """Runs out at the first reading after the exact search has read it (the MILP's encoding)."""

    def check(self, phase: str) -> None:
        if phase == labels.PHASE:
            self.left_checks[0] = 0
        elif self.left_checks[0] == 0:
            raise self.reached(phase)


def test_the_time_limit_inside_the_search_answers_its_best_path_as_feasible(monkeypatch):
    """Out of time with a path found: that path, re-timed and checked, `feasible` (not `unknown`, not `optimal`)."""
    model, text = _n20()
    monkeypatch.setattr(labels, "CHECK_EVERY", 1)
    full = _search(model)[0].run()
    assert full.proven and full.labels > 40
    search = _search(model)[0]
    search.deadline = ExpiresAfter.checks(full.labels - 5)
    cut = search.run()
    assert not cut.proven and cut.why_stopped == "deadline" and cut.path is not None and cut.value >= full.value
    r = compile_model(model, text=text, deadline=_ExpiresInSearch.checks(full.labels - 5))
    assert r.status == "feasible" and "proof" not in r.stats, r.message
    assert r.objective == cut.value and r.check.valid
    assert "ran out while searching the arc model exactly" in r.message and "not proven optimal" in r.message
    from tgolc.compiler.commands import model_line
    assert "no MILP built: the exact search's best path" in model_line(r, True)  # the command line's model line
    early = compile_model(model, text=text, deadline=_ExpiresInSearch.checks(0))  # before any path: nothing to answer
    assert early.status == "unknown" and "searching the arc model exactly" in early.message


def test_a_milp_out_of_time_answers_the_search_s_best_path_as_feasible(monkeypatch):
    """The search out of labels with a path, then the time limit reached while the MILP is built: the path."""
    model, text = _n20()
    full = _search(model)[0].run()
    monkeypatch.setattr(labels, "CHECK_EVERY", 1)  # the search reads the deadline (arming it) at once
    monkeypatch.setattr(labels, "LABELS", full.labels // 2)
    r = compile_model(model, text=text, deadline=_ExpiresAfterSearch.checks(1))
    assert r.status == "feasible" and "proof" not in r.stats, r.message
    assert r.objective >= full.value and r.check.valid and "not proven optimal" in r.message
    monkeypatch.setattr(labels, "LABELS", 0)  # no path: the time limit's `unknown`, as before
    assert compile_model(model, text=text, deadline=_ExpiresAfterSearch.checks(1)).status == "unknown"


def test_a_disjunction_left_in_a_guard_is_refused():
    """Grounding splits the disjunctions of tests into edges; one left inside a guard is a choice of its own."""
    from tgolc.compiler.semantics.automaton import NOW, RLin, ROr
    from tgolc.compiler.semantics.linear import Lin
    now = Lin.var(NOW)
    with pytest.raises(labels.Refused, match="disjunction"):
        labels._guard_parts(ROr((RLin(now - Lin.num(2), "<="), RLin(Lin.num(5) - now, "<="))), None)
