"""`tgolc compile --explain`: the elastic model names the constructs to relax, with places and amounts, and
applying the change to the program text gives a program that compiles to the schedule the explanation
showed (compiler/explain.py, compiler/backends/milp/elastic.py)."""
from __future__ import annotations

import json
import shutil
from collections import Counter
from fractions import Fraction

import pytest
from hypothesis import given, note
from tgolc.compiler.api import compile_file, compile_model, explain_model, load_model, load_model_text
from tgolc.compiler.backends.milp.encode import has_strict
from tgolc.compiler.errors import CompileError
from tgolc.compiler.passes.ground import ground

from tests.cases import BY_ID, CASES, COMPILED_CASES
from tests.generators import examples, fixed
from tests.generators.programs import cases
from tests.support import copy_examples, run_cli

# per no-execution case of the corpus: the construct the least relaxation names (file, line, column, what
# the instance is), its amount, the row it loosens, and that change written into the program's text
EDITS = {
    "no_execution": dict(place=("no_execution.gol", 11, 23), what="the test (k = t1, lo = 5, hi = 6)", amount="1",
                         row="-x <= -5", old="window(t1, 5, 6);", new="window(t1, 4, 6);"),
    "coffee_late": dict(place=("coffee_robot.gol", 55, 9), what="the test (p = sue, t1 = 0, t2 = 8)", amount="8",
                        row="wait <= -8", old="wantsCoffee(sue, 0, 8);", new="wantsCoffee(sue, 0, 16);"),
    # a numeric argument over unknowns: the load of 16 fits when the dock closes 3 later
    "numargs_infeasible": dict(place=("numargs_infeasible.gol", 8, 32), what="the precondition of load(_)", amount="3",
                               row="t <= 6", old="t <= 6 and", new="t <= 9 and"),
}
NO_EXECUTION = [c for c in CASES if c.status == "no-execution"]
WITH_EXECUTION = [c for c in COMPILED_CASES if c.status == "execution"]


def test_every_no_execution_case_has_its_edit():
    assert {c.id for c in NO_EXECUTION} == set(EDITS)


def _copy(case, tmp_path):
    """The case's program (with the files it includes) in tmp_path, to be edited."""
    if case.program.parent.name == "examples":
        return copy_examples(tmp_path) / case.program.name
    target = tmp_path / case.program.name
    shutil.copy(case.program, target)
    return target


@pytest.mark.parametrize("case", NO_EXECUTION, ids=lambda c: c.id)
def test_the_relaxation_named_then_applied_compiles_to_the_schedule_shown(case, tmp_path):
    edit = EDITS[case.id]
    program = _copy(case, tmp_path)
    run = run_cli("compile", "--explain", "--json", program)
    assert run.status == 1, run
    why = json.loads(run.out)["explanation"]
    assert why["status"] == "least"
    (relaxed,) = why["relaxations"]
    assert (relaxed["file"].rsplit("/", 1)[-1], relaxed["line"], relaxed["col"]) == edit["place"]
    assert (relaxed["construct"], relaxed["kind"], relaxed["amount"]) == (edit["what"], "amount", edit["amount"])
    assert relaxed["rows"] == [{"row": edit["row"], "amount": edit["amount"]}]
    text = program.read_text(encoding="utf-8")
    assert text.count(edit["old"]) == 1
    program.write_text(text.replace(edit["old"], edit["new"]), encoding="utf-8")
    fixed = compile_file(program)
    assert fixed.status == "optimal"
    assert fixed.objective == Fraction(why["objective"])
    assert [(str(a.name), a.time) for a in fixed.schedule.actions][-1][1] == Fraction(why["schedule"][-1]["time"])


@pytest.mark.parametrize("case", WITH_EXECUTION, ids=lambda c: c.id)
def test_a_program_with_an_execution_needs_no_relaxation(case):
    """With nothing relaxed the elastic model is the step model: its optimum is the case's best makespan
    (no better where strict inequalities keep their margin: a window narrower than it is lost)."""
    why = explain_model(load_model(case.program), horizon=case.horizon)
    if why.relaxations:  # only a window narrower than the margin looks violated, and then no "least" is claimed
        assert "strict" in case.features and why.status != "least", why.render()
        return
    if "strict" in case.features:
        assert why.objective >= case.best_makespan
    else:
        assert why.objective == case.best_makespan


def test_the_human_explanation_shows_the_place_the_row_and_the_schedule(tmp_path):
    program = copy_examples(tmp_path) / "coffee_late.gol"
    run = run_cli("compile", "--explain", program)
    assert run.status == 1
    lines = run.out.splitlines()
    assert lines[0].startswith("infeasible: the program has no execution")
    assert lines[2] == "the least relaxation that gives an execution of at most 30 actions changes 1 construct"
    assert lines[3].endswith("coffee_robot.gol:55:9: the test (p = sue, t1 = 0, t2 = 8) must allow 8 more")
    assert lines[4].strip().startswith("?(wantsCoffee(p, t1, t2)") and lines[5].strip().startswith("^^^")
    assert "then this schedule exists (makespan = 130):" in lines
    assert lines[-1].split() == ["130", "giveCoffee(mary)"]


def test_by_default_an_infeasible_compile_explains_in_short(tmp_path):
    program = copy_examples(tmp_path) / "coffee_late.gol"
    run = run_cli("compile", program)
    assert run.status == 1
    assert "why: the least relaxation that gives an execution of at most 30 actions changes 1 construct" in run.out
    assert "coffee_robot.gol:55:9: the test (p = sue, t1 = 0, t2 = 8) must allow 8 more" in run.out
    assert "then this schedule exists" not in run.out and "^" not in run.out


def test_a_program_with_an_execution_has_nothing_to_explain():
    run = run_cli("compile", "--explain", BY_ID["sequence"].program)
    assert run.status == 0 and "nothing to explain" in run.out


def test_a_precondition_that_cannot_hold_is_dropped(tmp_path):
    """A fluent literal is relaxed by dropping it (one binary per construct), named at the `poss` formula."""
    program = tmp_path / "poss.gol"
    program.write_text("fluent ready { true after prepare(t); }\naction prepare(t);\naction go(t) poss ready;\n"
                       "main { go(2); prepare(3) }\n", encoding="utf-8")
    run = run_cli("compile", "--explain", "--json", program)
    why = json.loads(run.out)["explanation"]
    (relaxed,) = why["relaxations"]
    assert (relaxed["line"], relaxed["col"], relaxed["kind"]) == (3, 19, "dropped")
    assert relaxed["construct"] == "the precondition of go"
    assert why["schedule"] == [{"action": "go", "time": "2"}, {"action": "prepare", "time": "3"}]
    program.write_text(program.read_text().replace(" poss ready", ""), encoding="utf-8")
    assert compile_file(program).objective == Fraction(why["objective"]) == Fraction(3)


def test_fewest_constructs_first_then_least_amount_then_the_objective(tmp_path):
    """Dropping a literal (the first branch) costs more than any amount; of two equal amounts (x >= 5 or
    y <= 3, each by 2), the better makespan wins: x relaxed, a(3), b(3)."""
    program = tmp_path / "ties.gol"
    main = "main { {?(f); a(1); never(2)} | {pi x { ?(x >= 5); a(x) }; pi y { ?(y <= 3); b(y) }} }"
    program.write_text("fluent f { true after never(t); }\naction never(t);\naction a(t);\naction b(t);\n"
                       f"{main}\n", encoding="utf-8")
    why = explain_model(load_model(program))
    (relaxed,) = why.relaxations
    assert (relaxed.span.line, relaxed.span.column, relaxed.amount) == (5, main.index("?(x") + 1, Fraction(2))
    assert why.schedule == [("a", Fraction(3)), ("b", Fraction(3))] and why.objective == Fraction(3)


def test_without_a_provable_bound_the_explanation_stays_within_the_horizon_tried(tmp_path):
    program = tmp_path / "loop.gol"
    program.write_text("action a(t);\nmain { { a(now + 1) }*; ?(now >= 4 and now <= 2) }\n", encoding="utf-8")
    run = run_cli("compile", "--horizon", "3", program)
    assert run.status == 1
    assert "why: the least relaxation that gives an execution of at most 3 actions changes 1 construct" in run.out


def test_interpret_names_the_failed_test_with_its_place():
    run = run_cli("interpret", BY_ID["coffee_late"].program)
    assert run.status == 1
    assert "coffee_robot.gol:55:9: the deepest point reached" in run.out and "violate this test" in run.out


N_GENERATED = 120


def test_on_generated_programs_an_explanation_relaxes_something_iff_the_compile_finds_no_execution():
    """Differential, on random programs (tests/generators): when the compile proves an optimum, the
    elastic model relaxes nothing and has the same optimum; when it proves there is no execution within
    the horizon, the explanation relaxes at least one construct, each named at a place (or says that no
    relaxation helps)."""
    tally: Counter = Counter()

    @fixed(N_GENERATED)
    @given(cases())
    def agree(case):
        model = load_model_text(case.text, "generated.gol")
        try:
            compiled = compile_model(model, horizon=case.horizon, objective=case.objective, time_limit=120)
        except CompileError:
            return
        if not compiled.bound_proven or compiled.status not in ("optimal", "infeasible"):
            return
        why = explain_model(model, horizon=case.horizon, objective=case.objective, time_limit=120)
        note(why.render())
        tally[compiled.status] += 1
        if compiled.status == "optimal":
            assert why.relaxations == []
            if compiled.objective_name != "none" and why.objective != compiled.objective:
                # the elastic model keeps the margin of strict inequalities (no narrower window is seen) ...
                assert has_strict(ground(model)), (why.objective, compiled.objective)
                # ... so its schedule can only be worse
                assert why.objective < compiled.objective if compiled.goal.maximize else why.objective > compiled.objective
        else:
            assert why.status == "none" or why.relaxations
            assert all(r.span is not None for r in why.relaxations)

    agree()
    print(f"outcomes: {dict(tally)}")
    assert tally["optimal"] >= 0.2 * examples(N_GENERATED) and tally["infeasible"] >= 1, tally
