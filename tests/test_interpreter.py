"""The reference interpreter: the paper's Do(program, S0, s) by depth-first search, then chooseTimes."""
from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path

import pytest
from tgolc.compiler.api import load_model_text
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.semantics import Limits

from tests.cases import BY_ID, COFFEE_PAPER, COFFEE_SECOND, from_schedule, load, sing
from tests.support import answers, interpreted

COFFEE = BY_ID["coffee"]
SINGING = BY_ID["singing"]
# the paper's text, in the project's shared folder beside the repository (skipped where it is not)
PAPER_TEXT = Path(__file__).resolve().parents[2] / "shared" / "seed" / "000_a491404009f269bd.txt"


@pytest.fixture(scope="module")
def coffee_all():
    """Every answer for coffee under the default (generous) limits."""
    return interpret(load(COFFEE.program), all=True)


@pytest.fixture(scope="module")
def coffee_first():
    return interpret(load(COFFEE.program))


@pytest.fixture(scope="module")
def singing_first():
    return interpret(load(SINGING.program))


# ---------------------------------------------------------------------------------------------- coffee
def test_coffee_first_answer_is_the_papers_schedule(coffee_first):
    assert coffee_first.status == "execution"
    assert len(coffee_first.executions) == 1
    assert from_schedule(coffee_first.executions[0].schedule) == COFFEE_PAPER
    assert len(COFFEE_PAPER) == 22


def _paper_printed_schedule() -> list:
    """The answer printed in Section 6.1 of the paper: S = do(giveCoffee(mary,165), do(..., s0))."""
    text = PAPER_TEXT.read_text(encoding="utf-8")
    term = re.search(r"S = (do\(.*?s0\))", text, re.S).group(1)
    term = "".join(term.split())
    steps = []
    for name, args in re.findall(r"do\((\w+)\(((?:[^()]|\([^()]*\))*)\),", term):
        parts = re.findall(r"\w+\(\w+\)|\w+", args)
        steps.append((name, tuple(parts[:-1]), parts[-1]))
    return steps[::-1]


@pytest.mark.skipif(not PAPER_TEXT.exists(), reason="the paper's text is not available")
def test_paper_schedule_transcription_matches_the_paper():
    assert _paper_printed_schedule() == COFFEE_PAPER


def test_coffee_has_exactly_two_answers(coffee_all):
    assert coffee_all.exhausted and not coffee_all.cut and not coffee_all.timed_out
    assert coffee_all.status == "execution"
    got = [from_schedule(e.schedule) for e in coffee_all.executions]
    assert len(got) == 2
    assert got[0] == COFFEE_PAPER
    assert got[1] == COFFEE_SECOND


def test_coffee_second_answer_serves_joe_bill_mary_sue(coffee_all):
    second = from_schedule(coffee_all.executions[1].schedule)
    assert [args[0] for name, args, _ in second if name == "giveCoffee"] == ["joe", "bill", "mary", "sue"]
    pickups = [t for name, _, t in second if name == "pickupCoffee"]
    assert pickups == ["80", "100", "120", "140"]  # mary's pickup at 120
    assert second[-1] == ("giveCoffee", ("sue",), "155")


def test_coffee_objectives_are_the_makespans(coffee_all):
    assert [e.schedule.objective for e in coffee_all.executions] == [("makespan", 165), ("makespan", 155)]
    assert min(e.schedule.objective[1] for e in coffee_all.executions) == COFFEE.best_makespan


def test_coffee_answers_respect_the_domain(coffee_all):
    """Independently of the expected schedules: everyone gets coffee once, inside the window they
    asked for, the robot's trips take the travel times, and time never goes backwards."""
    model = load(COFFEE.program)
    windows = {str(p): (lo, hi) for p, lo, hi in model.relations["wantsCoffee"].rows}
    travel = {(str(a), str(b)): v for (a, b), v in model.functions["travelTime"].table.items()}
    for ex in coffee_all.executions:
        acts = ex.schedule.actions
        times = [a.time for a in acts]
        assert times == sorted(times) and times[0] >= model.start
        given = [(a.args[0], a.time) for a in acts if a.name == "giveCoffee"]
        assert sorted(p for p, _ in given) == sorted(windows)
        for person, t in given:
            lo, hi = windows[person]
            assert lo <= t <= hi
        for start, end in zip(acts, acts[1:]):
            if start.name == "startGo":
                assert end.name == "endGo" and end.args == start.args
                assert end.time - start.time == travel[start.args]


def test_first_answer_alone_equals_first_of_all(coffee_first, coffee_all):
    assert coffee_first.executions[0].schedule.actions == coffee_all.executions[0].schedule.actions
    assert not coffee_first.exhausted  # it stopped after the first answer


# ---------------------------------------------------------------------------------------------- singing
def test_singing_first_answer(singing_first):
    got = from_schedule(singing_first.executions[0].schedule)
    assert got == sing(COFFEE_PAPER)
    trips = sum(1 for name, _, _ in COFFEE_PAPER if name == "startGo")
    assert trips == 7
    assert len(got) == 22 + 2 * trips == 36
    # the coffee schedule is what is left without the songs
    assert [s for s in got if s[0] not in ("startSing", "endSing")] == COFFEE_PAPER
    # the robot sings exactly while it is in transit
    for i, (name, _, t) in enumerate(got):
        if name == "startGo":
            assert [s[0] for s in got[i:i + 4]] == ["startGo", "startSing", "endSing", "endGo"]
            assert got[i + 1][2] == t and got[i + 2][2] == got[i + 3][2]


# ---------------------------------------------------------------------------------------------- the corpus
def test_corpus_status(case):
    assert interpreted(case).status == case.status


def test_corpus_execution_count(case):
    assert len(interpreted(case).executions) == case.executions


def test_corpus_answers_in_search_order(case):
    assert answers(case) == case.answers


def test_corpus_makespans(case):
    result = interpreted(case)
    got = [e.schedule.objective for e in result.executions]
    assert got == [("makespan", m) for m in case.makespans]
    if case.best_makespan is None:
        assert not got
        return
    best_chosen = min(m for _, m in got)
    assert best_chosen >= case.best_makespan  # chooseTimes never beats the optimum
    if not case.attained:
        assert best_chosen > case.best_makespan
    elif "lexicographic" not in case.features:
        assert best_chosen == case.best_makespan
    else:
        assert best_chosen > case.best_makespan


def test_corpus_answers_fit_the_horizon(case):
    for ex in interpreted(case).executions:
        assert len(ex.schedule.actions) <= case.horizon


def test_no_execution_is_reported_as_such_without_a_bound():
    result = interpret(load(BY_ID["no_execution"].program), all=True)
    assert result.executions == [] and result.exhausted and not result.cut
    assert result.status == "no-execution"


# `tgolc interpret` said only "no execution"; now it names the deepest point the search reached (the most actions
# performed) and the test or precondition that failed there, with its place
def test_no_execution_names_the_deepest_failure_and_its_place():
    program = BY_ID["no_execution"].program
    result = interpret(load(program), all=True)
    assert result.status == "no-execution" and result.deepest.depth == 1
    assert [a.name for a in result.deepest.sit.actions()] == ["work"]
    why = result.deepest.why
    assert why.kind == "precondition" and why.message == "the precondition of work(t1) is false"
    assert (why.span.line, why.span.column) == (8, 30)  # the `poss` formula of work
    text = result.explanation().splitlines()
    assert text[0] == f"{program}:8:30: the deepest point reached, after 1 action (work(t1)): {why.message}"
    assert text[1].strip().startswith("action work(k: Task, t) poss not finished(k)") and text[2].strip().startswith("^")
    assert result.deepest_json() == {"actions": ["work(t1)"], "kind": "precondition", "reason": why.message,
                                     "at": f"{program}:8:30"}


@pytest.mark.parametrize("src, depth, kind, place, message", [
    # a test that fails after two actions, deeper than the `|` alternative that fails at once
    ("relation r(number);\nr(1);\nr(2);\naction a(t);\naction b(t);\n"
     "main { ?(false) | a(1); b(2); pi x { ?(r(x) and x > 5); a(x) } }\n", 2, "test", (6, 38), "this test is false here"),
    ("action a(t);\naction b(t) poss false;\nmain { a(1); b(2) }\n", 1, "precondition", (2, 18),
     "the precondition of b(2) is false"),
    ("action a(t);\nmain { a(5); a(now - 1) }\n", 1, "time", (2, 14), "time goes backwards: a(4) starts before now = 5"),
    ("action a(t);\nmain { pi x { ?(x <= 3); a(5); a(x) } }\n", 1, "constraint", (2, 32),
     "a: the time violates the program's temporal constraints or the precondition"),
])
def test_the_deepest_failure_is_reported(src, depth, kind, place, message):
    result = interpret(load_model_text(src, "p.gol"), all=True)
    assert result.status == "no-execution"
    failure = result.deepest
    assert (failure.depth, failure.why.kind, failure.why.message) == (depth, kind, message)
    assert (failure.why.span.line, failure.why.span.column) == place
    assert result.explanation().startswith(f"p.gol:{place[0]}:{place[1]}: the deepest point reached, after {depth} action")


def test_an_execution_needs_no_explanation():
    result = interpret(load(BY_ID["sequence"].program))
    assert result.executions and result.explanation() is None and result.deepest_json() is None


def test_strict_inequality_note():
    result = interpreted(BY_ID["strict"])
    (ex,) = result.executions
    assert ex.schedule.actions[0].time == 3
    assert len(ex.notes) == 1 and "infimum 2" in ex.notes[0] and "not attained" in ex.notes[0]
    assert not interpreted(BY_ID["real_pi"]).executions[0].notes


def test_rational_times_are_exact():
    (ex,) = interpreted(BY_ID["real_pi"]).executions
    assert ex.schedule.actions[0].time == Fraction(7, 3)


# ---------------------------------------------------------------------------------------------- bounds
LOOP = "action a(t);\nmain { while true do a(now) endwhile }\n"


def test_max_steps_cuts_an_endless_loop():
    result = interpret(load_model_text(LOOP), all=True, limits=Limits(max_steps=25), time_limit=120)  # only a hang
    assert not result.timed_out
    assert result.executions == []
    assert result.cut
    assert result.status != "no-execution"
    assert result.status == "unknown"


def test_max_unfold_cuts_recursion_without_actions():
    model = load_model_text("action a(t);\nproc p p endproc\nmain { p }\n")
    result = interpret(model, all=True, limits=Limits(max_steps=10, max_unfold=50))
    assert result.executions == [] and result.cut and result.status == "unknown"


def test_max_steps_cut_keeps_the_answers_found():
    star = BY_ID["star"]
    result = interpret(load(star.program), all=True, limits=Limits(max_steps=3))
    assert [from_schedule(e.schedule) for e in result.executions] == star.answers[:1]
    assert result.cut and result.status == "execution"


def test_a_bound_the_search_never_reaches_is_not_a_cut():
    result = interpret(load(BY_ID["sequence"].program), all=True, limits=Limits(max_steps=3))
    assert result.exhausted and not result.cut


def test_time_limit():
    result = interpret(load_model_text(LOOP), all=True, limits=Limits(max_steps=10**6), time_limit=0.3)
    assert result.timed_out and result.executions == []
    assert result.status == "unknown"
    assert result.seconds < 60  # generous: it stops soon after 0.3 s, however loaded the machine


# ---------------------------------------------------------------------------------------------- semantics details
def _run(src: str, **kw) -> list[list[str]]:
    result = interpret(load_model_text(src), all=True, **kw)
    return [[str(a) for a in e.schedule.actions] for e in result.executions]


def test_choice_star_and_while_try_the_paper_order():
    # `|` left first; `*` and `while` stop first (nil | body; star)
    src = "action a(t);\naction b(t);\nmain { { a(1) | b(2) }; {a(now)}* }\n"
    assert _run(src, limits=Limits(max_steps=3)) == [
        ["a(1)"], ["a(1)", "a(1)"], ["a(1)", "a(1)", "a(1)"], ["b(2)"], ["b(2)", "a(2)"], ["b(2)", "a(2)", "a(2)"]]


def test_pi_variables_shadow():
    assert _run("action a(t);\nmain { pi x [ pi x [ ?(x >= 5); a(x) ]; ?(x >= 7); a(x) ] }\n") == [["a(5)", "a(7)"]]


def test_quantifiers_and_unicode_connectives():
    src = """
    sort S = {a1, a2, a3};
    relation r(S);
    r(a2); r(a3);
    fluent done(x: S) { true after act(x, t); }
    action act(x: S, t);
    action fin(t);
    main { pi x: S [ ?(r(x) ∧ ¬done(x)); act(x, now + 1) ];
           ?(∃ y (r(y) ∧ done(y))); ?(∀ y (done(y) ⊃ r(y))); fin(now) }
    """
    assert _run(src) == [["act(a2, 1)", "fin(1)"], ["act(a3, 1)", "fin(1)"]]


def test_conditional_effects():
    src = """
    sort S = {a1, a2};
    fluent on(x: S) { true after sw(x, t) when not on(x); false after sw(x, t) when on(x); }
    action sw(x: S, t);
    main { sw(a1, 1); sw(a1, 2); ?(not on(a1)); sw(a2, 3); ?(on(a2) iff not on(a1)) }
    """
    assert _run(src) == [["sw(a1, 1)", "sw(a1, 2)", "sw(a2, 3)"]]


@pytest.mark.parametrize("test, first", [
    ("x >= 2 or x <= -1", "2"),        # the second disjunct is before start = 0
    ("1 <= x < 4", "1"),               # chained comparison
    ("not (x < 3)", "3"),              # negation of a comparison over an unknown
    ("-x <= -3 and 2 * x - 1 >= 6", "7/2"),
    ("x / 2 >= 3", "6"),
])
def test_linear_tests_over_a_real_variable(test, first):
    assert _run(f"action a(t);\nmain {{ pi x [ ?({test}); a(x) ] }}\n") == [[f"a({first})"]]


# regression (142a2d9): negation was pushed into a comparison with an undefined function value
# (f(a2) <= 3 became f(a2) > 3), so the test and its negation were both false and an `if` on it ran
# neither branch; under negation as failure the else branch runs
def test_negation_of_an_atom_with_an_undefined_function_is_true():
    src = """
    sort S = {a1, a2};
    function f(S): number;
    f(a1) = 1;
    action go(t);
    action stay(t);
    main { if f(a2) <= 3 then go(1) else stay(1) endif }
    """
    assert _run(src) == [["stay(1)"]]


def test_an_atom_with_an_undefined_function_is_false():
    src = "sort S = {a1, a2};\nfunction f(S): number;\nf(a1) = 1;\naction a(t);\nmain { ?(f(a2) <= 3); a(1) }\n"
    assert _run(src) == []


def test_a_true_effect_wins_over_a_false_one():
    # successor state axiom: F(do(a, s)) == gamma+ or (F(s) and not gamma-)
    src = "fluent f { true after a(t); false after a(t); }\naction a(t);\naction b(t) poss f;\nmain { a(1); b(2) }\n"
    assert _run(src) == [["a(1)", "b(2)"]]


def test_effects_are_evaluated_in_the_situation_before_the_action():
    src = """
    fluent n: number { initially 1; = n * 2 after dbl(t); = n + 10 after add(t); }
    fluent m: number { initially 0; = n after dbl(t); }
    action dbl(t);
    action add(t);
    action at(t);
    main { dbl(0); add(0); dbl(0); at(n + m) }
    """
    # n: 1 -> 2 -> 12 -> 24; m takes n's value before each dbl: 1, then 12
    assert _run(src) == [["dbl(0)", "add(0)", "dbl(0)", "at(36)"]]


def test_an_execution_without_actions():
    result = interpret(load_model_text("action a(t);\ninitially start = 3;\nmain { nil }\n"))
    (ex,) = result.executions
    assert ex.schedule.actions == [] and ex.schedule.objective == ("makespan", 3)


def test_coffee_needs_no_constraint_solver(monkeypatch):
    """The interpreter's search and chooseTimes on coffee run on the store's difference graph alone
    (runtime/store.py): z3 is never asked, and the answer is still the paper's."""
    from tgolc.runtime import store

    def asked(*args, **kwargs):
        raise AssertionError("the store asked z3")
    monkeypatch.setattr(store._Z3Mirror, "check", asked)
    monkeypatch.setattr(store, "z3_choose_times", asked)
    first = interpret(load(COFFEE.program))
    assert from_schedule(first.executions[0].schedule) == COFFEE_PAPER


def test_a_sum_of_unknowns_in_a_window_keeps_the_papers_choice():
    """pickup(t + wait) with the window on t + wait + 10: the action's time is named (one unknown),
    and chooseTimes still takes the earliest time the window allows."""
    m = load_model_text("""
        action leave(t); action pickup(t); action give(t);
        relation window(number, number);
        window(50, 60);
        main { pi t0 [ ?(t0 >= 3); leave(t0) ];
               pi t1, t2, wait [ ?(window(t1, t2) and wait >= 0 and t1 <= now + wait + 10 <= t2);
                                 pickup(now + wait); give(now + 10) ] }
    """)
    (ex,) = interpret(m).executions
    assert [(a.name, a.time) for a in ex.schedule.actions] == [("leave", 3), ("pickup", 40), ("give", 50)]
