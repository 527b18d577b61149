"""The compiler against the reference interpreter and checker, on random programs (tests/generators).

For every generated case (a domain, a program, a horizon H and an objective):
* the compiler finds an execution within H iff the interpreter finds one of at most H actions;
* every compiled schedule is accepted by the checker;
* the compiled optimum (makespan, fewest actions, a numeric objective) equals the best value over
  every interpreter execution and every time assignment it allows (tests/generators/oracle.py);
* HiGHS and SCIP agree on the status and the optimal value; so do HiGHS and Z3 (the exact backend), the
  optima equal as Fractions;
* programs that do one action in two object states, its effects reading the object fluent (`A; move(o);
  A; ?(...)`, generators `object_state_cases`), compile to the same optimum;
* the checker accepts every interpreter answer;
* the checker rejects a mutated schedule (time shifted, actions swapped, dropped, duplicated,
  argument changed, action appended) unless the mutant is itself an execution.

A CompileError (a construct the compiler refuses) skips the example for the compiler; refusals are
counted and must stay rare. Settings: tests/generators/__init__.py (fixed seed, TGOLC_LONG_TESTS).
"""
from __future__ import annotations

from collections import Counter
from fractions import Fraction

import pytest
from hypothesis import assume, given, note
from hypothesis import strategies as st
from tgolc.compiler.api import compile_file, compile_model, load_model_text
from tgolc.compiler.errors import CompileError, SolverError
from tgolc.compiler.result import Objective
from tgolc.runtime.checker import check_schedule
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.semantics import Limits
from tgolc.runtime.trace import Schedule, TimedAction

from tests.cases import FOUND_CASES, OPEN_BUGS
from tests.generators import examples, fixed
from tests.generators.oracle import best_value, is_execution, objective_of
from tests.generators.programs import (
    DEEP_LEVELS,
    cases,
    concurrent_cases,
    deep_cases,
    deepening_cases,
    numeric_cases,
    object_state_cases,
)

INTERPRET_SECONDS = 20
REFUSALS_ALLOWED = 0.05  # of the examples


def _model(case):
    return load_model_text(case.text, "generated.gol")


def _compile(model, case, tally: Counter, solver: str = "HIGHS"):
    """The compiled result, or None when the compiler refuses the program (counted)."""
    try:
        return compile_model(model, horizon=case.horizon, objective=case.objective, solver=solver, time_limit=120)
    except (CompileError, SolverError) as e:  # SolverError: HiGHS refuses numbers out of its range
        tally["refused"] += 1
        note(f"refused: {e.render()}")
        return None


def examples_run(tally: Counter) -> int:
    return sum(tally.values())


def _assert_refusals_rare(tally: Counter, n: int) -> None:
    assert tally["refused"] <= REFUSALS_ALLOWED * examples(n), tally


def _assert_checked(model, result, horizon: int) -> None:
    assert result.check is not None and result.check.valid
    assert check_schedule(model, result.schedule).valid
    assert len(result.schedule.actions) <= horizon


# ---------------------------------------------------------------------------------------------
N_EXISTS = 300


def test_compiler_finds_an_execution_within_the_horizon_iff_the_interpreter_does():
    tally: Counter = Counter()

    @fixed(N_EXISTS)
    @given(cases())
    def exists(case):
        model = _model(case)
        truth = interpret(model, limits=Limits(max_steps=case.horizon), time_limit=INTERPRET_SECONDS)
        assume(not truth.timed_out)
        result = _compile(model, case, tally)
        if result is None:
            return
        tally[result.status] += 1
        if not result.bound_proven:  # a time bound assumed, not proven: no proof either way, but never a wrong one
            tally["assumed bound"] += 1
            assert result.status in ("feasible", "unknown", "unbounded"), result.message
            if truth.executions and result.schedule is not None:
                _assert_checked(model, result, case.horizon)
            return
        if truth.executions:
            assert result.status in ("optimal", "unbounded") or not result.attained, result.message
            _assert_checked(model, result, case.horizon)
        else:
            assert result.status == "infeasible", result.message
            assert result.schedule is None

    exists()
    print(f"examples: {examples_run(tally)}; outcomes: {dict(tally)}")  # shown by pytest -s / -rP
    _assert_refusals_rare(tally, N_EXISTS)
    assert tally["optimal"] >= 0.2 * examples(N_EXISTS) and tally["infeasible"] >= 0.1 * examples(N_EXISTS), tally


N_DEEP = 20


def test_deep_non_tail_recursion_compiles_to_the_interpreters_best_within_the_horizon():
    """Return stacks of 65 to 72 frames bounded only by the horizon (issue 14): the compiler grounds them as
    deep as an execution within the horizon reaches, and finds the interpreter's best makespan, or none."""
    tally: Counter = Counter()

    @fixed(N_DEEP)
    @given(deep_cases())
    def deep(case):
        model = _model(case)
        objective = objective_of(model, case.objective)
        truth = best_value(model, objective, case.horizon, seconds=INTERPRET_SECONDS)
        assume(truth.complete)
        result = _compile(model, case, tally)
        if result is None:
            return
        if not result.bound_proven:  # times that grow geometrically (`3 * now`): proves nothing, claims nothing
            assert result.status in ("feasible", "unknown"), result.message
            tally["assumed bound"] += 1
            return
        if truth.value is None:  # (`infeasible` may be proven: a first action that is never possible)
            assert result.status in ("infeasible", "unknown"), result.message
            tally["no execution"] += 1
            return
        assert result.status == "optimal", result.message
        _assert_checked(model, result, case.horizon)
        assert result.objective == truth.value.value
        tally["optimal" if len(result.schedule.actions) > DEEP_LEVELS[0] else "optimal, shallow"] += 1

    deep()
    print(f"examples: {examples_run(tally)}; outcomes: {dict(tally)}")
    _assert_refusals_rare(tally, N_DEEP)
    assert tally["optimal"] >= 0.2 * examples(N_DEEP), tally


N_OPTIMUM = 300


def _judge_optimum(case, tally: Counter) -> None:
    """The compiled optimum against the best value over every interpreter execution within the horizon."""
    model = _model(case)
    objective = objective_of(model, case.objective)
    truth = best_value(model, objective, case.horizon, seconds=INTERPRET_SECONDS)
    assume(truth.complete)
    result = _compile(model, case, tally)
    if result is None:
        return
    maximize = objective[0] == "expr" and objective[1].sense == "maximize"
    if not result.bound_proven:  # assumed time bound: never optimal nor infeasible, never better than the truth
        tally["assumed bound"] += 1
        assert result.status in ("feasible", "unknown", "unbounded"), result.message
        if result.status == "feasible" and objective[0] != "none" and truth.value is not None \
                and truth.value.value is not None:
            assert (result.objective <= truth.value.value) if maximize else (result.objective >= truth.value.value)
        return
    if truth.value is None:
        assert result.status == "infeasible", result.message
        tally["no execution"] += 1
        return
    best = truth.value
    if best.value is None:  # unbounded: the compiler says so
        assert result.status == "unbounded", result.message
        tally["unbounded"] += 1
        return
    assert result.status == "optimal" or (result.status == "feasible" and not best.attained), result.message
    _assert_checked(model, result, case.horizon)
    note(f"best over {truth.executions} executions: {best}; compiled: {result.objective}")
    if objective[0] == "none":  # nothing to compare
        tally["none"] += 1
        return
    # the compiled action sequence has the same optimum (or infimum) ...
    trace = [(a.name, a.args, None) for a in result.schedule.actions]
    mine = best_value(model, objective, case.horizon, trace=trace).value
    assert mine.value == best.value
    # ... and the compiled schedule attains it when it can be attained
    if best.attained:
        assert result.objective == best.value
        tally["attained"] += 1
    else:
        assert (result.objective < best.value) if maximize else (result.objective > best.value)
        tally["infimum"] += 1


def test_compiled_optimum_equals_the_best_value_over_all_interpreter_executions():
    tally: Counter = Counter()

    @fixed(N_OPTIMUM)
    @given(cases())
    def optimum(case):
        _judge_optimum(case, tally)

    optimum()
    print(f"examples: {examples_run(tally)}; outcomes: {dict(tally)}")  # shown by pytest -s / -rP
    _assert_refusals_rare(tally, N_OPTIMUM)
    assert tally["attained"] >= 0.2 * examples(N_OPTIMUM), tally


N_OBJECT_STATE = 240


def test_an_action_done_in_two_object_states_compiles_to_the_best_value():
    """`A; move(o); A; ...` with effects of A that read the object fluent `loc` (generators/programs.py
    `object_state_cases`): each edge of A makes the effects of its own object state."""
    tally: Counter = Counter()

    @fixed(N_OBJECT_STATE)
    @given(object_state_cases())
    def optimum(case):
        _judge_optimum(case, tally)

    optimum()
    print(f"examples: {examples_run(tally)}; outcomes: {dict(tally)}")  # shown by pytest -s / -rP
    _assert_refusals_rare(tally, N_OBJECT_STATE)
    assert tally["attained"] >= 0.2 * examples(N_OBJECT_STATE), tally


N_NUMERIC = 160


def test_numeric_arguments_over_unknowns_compile_to_the_interpreters_best():
    """Issue 14: `pay(d, t)` with d a pi over reals, `now` or the fluent `spent`: the compiler's status and
    optimum against the best value over every interpreter execution and every time and argument."""
    tally: Counter = Counter()

    @fixed(N_NUMERIC)
    @given(numeric_cases())
    def optimum(case):
        model = _model(case)
        objective = objective_of(model, case.objective)
        truth = best_value(model, objective, case.horizon, seconds=INTERPRET_SECONDS)
        assume(truth.complete)
        tally["complementary effects"] += sum(e.kind == "value" for e in model.fluents["spent"].effects) == 2
        result = _compile(model, case, tally)
        if result is None:
            return
        tally[result.status] += 1
        maximize = objective[0] == "expr" and objective[1].sense == "maximize"
        if not result.bound_proven:
            tally["assumed bound"] += 1
            assert result.status in ("feasible", "unknown", "unbounded"), result.message
            if result.schedule is not None and result.status != "unbounded":
                _assert_checked(model, result, case.horizon)
            return
        if truth.value is None:
            assert result.status == "infeasible", result.message
            return
        best = truth.value
        if best.value is None:
            assert result.status == "unbounded", result.message
            return
        assert result.status == "optimal" or (result.status == "feasible" and not best.attained), result.message
        _assert_checked(model, result, case.horizon)
        if objective[0] == "none":
            return
        if best.attained:
            assert result.objective == best.value, (result.objective, best)
            tally["attained"] += 1
        else:
            assert (result.objective < best.value) if maximize else (result.objective > best.value)

    optimum()
    print(f"examples: {examples_run(tally)}; outcomes: {dict(tally)}")  # shown by pytest -s / -rP
    _assert_refusals_rare(tally, N_NUMERIC)
    assert tally["attained"] >= 0.2 * examples(N_NUMERIC) and tally["infeasible"] >= 1, tally
    assert tally["complementary effects"] >= 1, tally  # spent's two value effects with complementary conditions


N_INTERPRET_BEST = 120


def test_interpret_all_best_is_the_best_value_over_every_execution_and_time():
    """`interpret --all` (issue 14): the best of its executions' optima, for the program's objective or
    --objective, is the oracle's best value, which the compiled optimum equals (the test above)."""
    seen: Counter = Counter()

    @fixed(N_INTERPRET_BEST)
    @given(cases())
    def agree(case):
        model = _model(case)
        objective = objective_of(model, case.objective)
        truth = best_value(model, objective, case.horizon, seconds=INTERPRET_SECONDS)
        assume(truth.complete)
        result = interpret(model, all=True, limits=Limits(max_steps=case.horizon), time_limit=INTERPRET_SECONDS,
                           objective=Objective.of(objective))
        assume(result.exhausted and not result.timed_out)
        assert all(e.schedule.objective[0] == result.objective.name for e in result.executions)
        best = result.best()
        if truth.value is None or not result.objective.valued:
            assert best is None
            return
        seen[objective[0]] += 1
        _, opt = best
        assert (opt.bound, opt.attained) == (truth.value.value, truth.value.attained), case.text

    agree()
    print(f"compared: {dict(seen)}")
    assert seen["expr"] >= 1 and seen["makespan"] >= 1, seen


N_SOLVERS = 100


def _agrees_with_highs(solver: str, n: int) -> None:
    """On n generated programs the other solver's status and optimum (exact, re-timed by the reference
    semantics) are HiGHS's, and its schedules are checked."""
    tally: Counter = Counter()

    @fixed(n)
    @given(cases())
    def agree(case):
        model = _model(case)
        highs = _compile(model, case, tally)
        if highs is None:
            return
        other = _compile(model, case, tally, solver=solver)
        assert other.status == highs.status, (other.message, highs.message)
        assert other.objective == highs.objective
        tally[highs.status] += 1
        if other.schedule is not None:
            _assert_checked(model, other, case.horizon)

    agree()
    print(f"examples: {examples_run(tally)}; outcomes: {dict(tally)}")  # shown by pytest -s / -rP
    _assert_refusals_rare(tally, n)


def test_highs_and_scip_agree_on_status_and_optimal_value():
    pytest.importorskip("pyscipopt")
    _agrees_with_highs("SCIP", N_SOLVERS)


N_EXACT = 40  # the exact backend is slower: fewer examples (10 in the default run)


def test_highs_and_z3_agree_on_status_and_exact_optimal_value():
    """Z3 solves the same model with rational numbers and strict rows kept strict (compiler/backends/z3): the
    statuses agree, and the exact optima (Fractions, re-timed by the reference semantics) are equal."""
    pytest.importorskip("z3")
    _agrees_with_highs("Z3", N_EXACT)


N_DEEPENING = 60


def test_deepening_says_optimal_only_when_no_longer_execution_is_better():
    """Without --horizon the compiler deepens h, 2h, 4h, ...: its answer is the best within the horizon it
    reports, and `optimal` only when no execution with up to `case.horizon` more actions beats it
    (tests/cases/found/deepening_loop.gol: the first horizon with a schedule is not the last word)."""
    tally: Counter = Counter()

    @fixed(N_DEEPENING)
    @given(deepening_cases())
    def deepened(case):
        model = _model(case)
        objective = objective_of(model, case.objective)
        try:
            result = compile_model(model, objective=case.objective, time_limit=120)
        except CompileError as e:
            tally["refused"] += 1
            note(f"refused: {e.render()}")
            return
        tally[result.status] += 1
        note(f"compiled: {result.status}, {result.objective}, horizon {result.horizon}: {result.message}")
        if result.schedule is None:
            if result.status == "infeasible" and result.horizon is not None:
                within = best_value(model, objective, result.horizon, seconds=INTERPRET_SECONDS)
                assume(within.complete)
                assert within.value is None
            return
        assert result.check.valid
        if result.status not in ("optimal", "feasible") or not result.bound_proven or objective[0] == "none":
            return
        maximize = objective[0] == "expr" and objective[1].sense == "maximize"
        reach = (result.horizon or len(result.schedule.actions)) + (case.horizon if result.status == "optimal" else 0)
        truth = best_value(model, objective, reach, seconds=INTERPRET_SECONDS)
        assume(truth.complete and truth.value is not None and truth.value.value is not None)
        best = truth.value.value
        if result.status == "optimal":  # over every execution: none within reach is better
            tally["optimal checked"] += 1
            assert (result.objective >= best) if maximize else (result.objective <= best), (best, result.message)
        elif result.attained and result.gap in (None, 0.0):  # the best within its horizon
            tally["best within horizon checked"] += 1
            assert result.objective == best, (best, result.message)

    deepened()
    print(f"examples: {examples_run(tally)}; outcomes: {dict(tally)}")  # shown by pytest -s / -rP
    _assert_refusals_rare(tally, N_DEEPENING)
    assert tally["feasible"] >= 1 and tally["optimal checked"] >= 1, tally


N_ANSWERS = 150


@fixed(N_ANSWERS)
@given(cases(max_horizon=5))
def test_checker_accepts_every_interpreter_answer(case):
    model = _model(case)
    run = interpret(model, all=True, limits=Limits(max_steps=case.horizon), time_limit=INTERPRET_SECONDS)
    for ex in run.executions[:30]:
        verdict = check_schedule(model, ex.schedule)
        assert verdict.valid, (ex.schedule.table(), verdict.render())


N_SHAPES = 200


def test_the_generator_draws_the_shapes_of_issue_10():
    """Numeric parameters that change along a tail recursion (`p0(T + 2)`, item 6), strict bounds on the counter
    in preconditions (`poss count < 3`, item 4) and real windows narrower than the MILP's margin for strict
    inequalities (`x0 < now + 1.00005`) are among the drawn programs, so the properties above cover them; so
    are numeric arguments, over unknowns too (`pay(x0, now + 1)`, issue 14)."""
    import re

    tally: Counter = Counter()

    @fixed(N_SHAPES, scaled=False)
    @given(cases())
    def draw(case):
        tally["stride"] += bool(re.search(r"\bp\d+\(T \+ \d+\)", case.text))
        tally["strict"] += bool(re.search(r"poss count < \d|poss \(?count < \d", case.text))
        tally["close"] += bool(re.search(r"x\d+ <=? now \+ \d\.00005\b", case.text))  # narrower than the margin

        tally["poss"] += "Poss" in case.features  # issue 14: poss(a(...)) in tests, exogenous actions declared
        tally["exogenous"] += "exogenous" in case.features
        tally["numeric-args"] += bool(re.search(r"\bpay\(\S", case.text.split("action pay")[-1]))  # a call or poss of pay(d, t)
        tally["unknown-args"] += bool(re.search(r"\bpay\((x\d|lo\d|hi\d|n|T|now|spent)\b", case.text.split("action pay")[-1]))

    draw()
    assert tally["stride"] >= 0.05 * N_SHAPES and tally["strict"] >= 0.05 * N_SHAPES, tally
    assert tally["poss"] >= 0.05 * N_SHAPES and tally["exogenous"] >= 0.05 * N_SHAPES, tally
    assert tally["close"] >= 0.02 * N_SHAPES and tally["numeric-args"] >= 0.05 * N_SHAPES, tally
    assert tally["unknown-args"] >= 0.02 * N_SHAPES, tally


# ---------------------------------------------------------------------------------------------
# mutation tests for the checker
Step = tuple[str, tuple[str, ...], Fraction]
MUTATIONS = ["shift", "swap", "drop", "duplicate", "argument", "append"]


@st.composite
def mutants(draw, model, steps: list[Step]) -> tuple[str, list[Step]]:
    """One mutation that changes the schedule (an append when no other one can)."""
    kinds = [k for k in MUTATIONS if _applicable(k, model, steps)]
    kind = draw(st.sampled_from(kinds))
    steps = list(steps)
    i = draw(st.sampled_from([i for i in range(len(steps)) if _applicable(kind, model, steps[i:i + 1] + steps)]
                             or [0]))
    if kind == "shift":
        delta = draw(st.sampled_from([Fraction(-1), Fraction(1), Fraction(-1, 2), Fraction(1, 3), Fraction(2)]))
        steps[i] = (steps[i][0], steps[i][1], steps[i][2] + delta)
    elif kind == "swap":
        j = draw(st.sampled_from([j for j in range(len(steps)) if steps[j] != steps[i]]))
        steps[i], steps[j] = steps[j], steps[i]
    elif kind == "drop":
        del steps[i]
    elif kind == "duplicate":
        steps.insert(i, steps[i])
    elif kind == "argument":
        name, args, t = steps[i]
        others = [v for v in _values(model, model.actions[name].params[0]) if v != args[0]]
        steps[i] = (name, (draw(st.sampled_from(others)),) + args[1:], t)
    else:
        steps.insert(draw(st.integers(0, len(steps))), draw(_some_step(model, steps)))
    return kind, steps


def _applicable(kind: str, model, steps: list[Step]) -> bool:
    """Can this mutation change the schedule? (For argument and swap: of its first step.)"""
    if kind == "append":
        return True
    if not steps:
        return False
    if kind == "swap":
        return any(s != steps[0] for s in steps)
    if kind == "argument":
        name, args, _ = steps[0]
        return bool(args) and len(_values(model, model.actions[name].params[0])) > 1
    return True


def _values(model, param) -> list[str]:
    """What a schedule may give the parameter: its sort's objects, or some numbers for `d: number`."""
    if param.sort == "number":
        return ["0", "1", "1/2", "2", "3"]
    return [str(o) for o in model.domain(param.sort)]


@st.composite
def _some_step(draw, model, steps) -> Step:
    name = draw(st.sampled_from(sorted(model.actions)))
    args = tuple(draw(st.sampled_from(_values(model, p))) for p in model.actions[name].params)
    last = steps[-1][2] if steps else model.start
    return name, args, last + draw(st.sampled_from([0, 1, 2, Fraction(1, 2)]))


N_MUTANTS = 250


def test_checker_rejects_every_mutant_that_is_not_an_execution():
    tally: Counter = Counter()

    @fixed(N_MUTANTS)
    @given(cases(), st.data())
    def mutated(case, data):
        model = _model(case)
        run = interpret(model, all=True, limits=Limits(max_steps=case.horizon), time_limit=INTERPRET_SECONDS)
        assume(run.executions)
        valid = [ex.schedule for ex in run.executions[:10]]
        if data.draw(st.booleans(), label="mutate the compiled schedule"):  # optimal times, not chooseTimes'
            compiled = _compile(model, case, tally)
            valid = [compiled.schedule] if compiled is not None and compiled.schedule is not None else valid
        schedule = data.draw(st.sampled_from(valid), label="valid schedule")
        original = [(a.name, a.args, a.time) for a in schedule.actions]
        kind, steps = data.draw(mutants(model, original), label="mutant")
        verdict = check_schedule(model, Schedule([TimedAction(*s) for s in steps]))
        truth = is_execution(model, steps)
        tally[f"{kind}-{'execution' if truth else 'rejected'}"] += 1
        assert verdict.valid == truth, verdict.render()
        if not verdict.valid:
            assert verdict.index is None or 1 <= verdict.index <= len(steps)

    mutated()
    print(f"examples: {examples_run(tally)}; outcomes: {dict(tally)}")  # shown by pytest -s / -rP
    rejected = sum(n for key, n in tally.items() if key.endswith("rejected"))
    assert rejected >= 0.3 * examples(N_MUTANTS), tally


# ---------------------------------------------------------------------------------------------
# bugs the properties found, minimised (each one is avoided by the generator until it is fixed)
# regression: a quantified object variable that the body does not mention, under `all` or `not some`, stopped the
# interpreter (and `tgolc compile`, whose exact re-timing runs the same semantics) with "`v` ranges over numbers: a
# universal quantifier over it needs a relation atom that binds it" once the body's atoms held (runtime/semantics.py
# none_of enumerated only the free variables of the rest of the body, so v stayed unbound). v is an object of sort
# A; the formulas mean `not on`, `on`, `true`, ... (also the corpus case tests/cases/found/vacuous_quantifier.gol)
@pytest.mark.parametrize("formula, holds", [("not some v: A (on)", False), ("all v: A (on)", True),
                                            ("all v: A (true)", True), ("some v: A (on)", True),
                                            ("all v: A, w: A (on and w = w)", True), ("not some v: A (not on)", True),
                                            ("all v: A (some w: A (not on))", False)])
def test_a_quantified_object_variable_the_body_does_not_mention(formula, holds):
    text = f"sort A = {{a1}};\nfluent on {{ initially true; }}\naction go(t);\nmain {{ ?({formula}); go(1) }}\n"
    model = load_model_text(text, "q.gol")
    assert bool(interpret(model, all=True).executions) == holds
    assert compile_model(model, horizon=1).status == ("optimal" if holds else "infeasible")


# regression (found by test_highs_and_scip_agree..., fixed in 252f5b3): when no control state could finish within
# the horizon, the flow row `sum f = 1` had no variables left (`0 = 1`); HiGHS called that infeasible, but cvxpy's
# SCIP interface dropped the empty row and answered `optimal` with every selector 0 (internal error: the MILP chose
# an action sequence the reference semantics cannot execute), or raised `ValueError: cannot reshape array of size 1
# into shape (2,)` when it was the only equality row
@pytest.mark.parametrize("program", [
    "action a(t);\nfluent f { true after a(t); }\nproc p a(1); {nil | p} endproc\nmain { p; a(1) }\n",
    "action a(t);\nproc p a(1); {nil | p} endproc\nmain { p; a(1) }\n",
], ids=["with-a-fluent", "without-fluents"])
@pytest.mark.parametrize("solver", ["HIGHS", "SCIP"])
def test_nothing_can_finish_within_the_horizon(program, solver):
    pytest.importorskip("pyscipopt")
    model = load_model_text(program, "p.gol")
    assert compile_model(model, horizon=1, solver=solver).status == "infeasible"
    result = compile_model(model, horizon=2, solver=solver)
    assert result.status == "optimal" and result.objective == 1


# ---------------------------------------------------------------------------------------------
# the corpus' found cases (tests/cases/found/): the compiler must reach each one's known optimum


@pytest.mark.parametrize("case", [pytest.param(c, id=c.id, marks=[pytest.mark.xfail(strict=True, reason=OPEN_BUGS[c.id])]
                                               if c.id in OPEN_BUGS else []) for c in FOUND_CASES])
@pytest.mark.parametrize("encoding", ["auto", "steps"])  # auto: the arc encoding where it applies
def test_found_case_compiles_to_its_best_makespan(case, encoding):
    result = compile_file(case.program, horizon=case.horizon, encoding=encoding)
    if case.status == "no-execution":
        assert result.status == "infeasible"
        return
    if not case.attained:
        assert result.status == "feasible" and f"the infimum {case.best_makespan} is not attained" in result.message
        assert result.objective > case.best_makespan and result.check.valid
        return
    assert result.status == "optimal" and result.objective == case.best_makespan
    assert result.check.valid


def test_an_unattained_infimum_is_not_called_optimal():
    model = load_model_text("action a(t);\nmain { pi x { ?(x > now); a(x) } }\n", "inf.gol")
    result = compile_model(model, horizon=1)
    better = Schedule([TimedAction("a", (), Fraction(1, 2))])
    assert check_schedule(model, better).valid
    assert result.status == "feasible" and "the infimum 0 is not attained" in result.message, result.message
    assert result.check.valid and result.objective > 0


@pytest.mark.parametrize("program, sequence, objective, attained, bound, value", [
    ("main { pi x { ?(x > now); a(x) } }", ["a"], None, False, 0, 1),  # a(1): within 1 of the open infimum 0
    ("main { pi x { ?(x > now and x <= 1/4); a(x) } }", ["a"], None, False, 0, Fraction(1, 4)),
    ("main { pi x { ?(x > 0); a(x) }; pi y { ?(y >= now + 5); b(y) } }", ["a", "b"], None, False, 5, 6),
    ("main { pi x { ?(x >= 2); a(x) } }", ["a"], None, True, 2, 2),
    ("main { pi x { ?(x >= 2 and x < 7); a(x) } }\nmaximize now;", ["a"], "expr", False, 7, 6),
    ("main { pi x { ?(x >= 2); a(x) } }\nmaximize now;", ["a"], "expr", False, None, 2),  # unbounded
    ("main { pi x { ?(x > 3); a(x) } | pi x { ?(x >= 3); a(x) } }", ["a"], None, True, 3, 3),  # attained wins a tie
    ("main { pi x { ?(x > 3); a(x) } | pi x { ?(x > 1 and x < 2); a(x) } }", ["a"], None, False, 1, Fraction(3, 2)),
])
def test_the_exact_retiming_says_when_the_optimum_is_not_attained(program, sequence, objective, attained, bound, value):
    """runtime/retime.py's Retimed.attained and .bound (for compiler/api.py to report an open infimum honestly):
    the schedule comes near the open bound and is an execution."""
    from tgolc.runtime.retime import retime

    model = load_model_text("action a(t);\naction b(t);\n" + program + "\n", "open.gol")
    spec = ("expr", model.objective) if objective else ("makespan", None)
    r = retime(model, [(name, ()) for name in sequence], spec, "open.gol")
    assert (r.attained, r.bound, r.objective) == (attained, bound, value)
    assert check_schedule(model, r.schedule).valid


# regression: the checker's verdict said `time goes backwards: b(2) starts before now = an unknown time` for the
# schedule a(3), b(2) of `main { pi x { ?(x >= 0); a(x) }; b(2) }`: the schedule fixes now = 3, but the message
# showed start(s) as the store's unknown instead of its value under the schedule's times
def test_a_time_going_backwards_names_the_time_it_goes_back_from():
    model = load_model_text("action a(t);\naction b(t);\nmain { pi x { ?(x >= 0); a(x) }; b(2) }\n", "back.gol")
    verdict = check_schedule(model, Schedule([TimedAction("a", (), Fraction(3)), TimedAction("b", (), Fraction(2))]))
    assert (verdict.kind, verdict.index) == ("time", 2)
    assert verdict.reason == "time goes backwards: b(2) starts before now = 3", verdict.reason
    late = check_schedule(model, Schedule([TimedAction("a", (), Fraction(7, 2)), TimedAction("b", (), Fraction(2))]))
    assert late.reason.endswith("now = 7/2"), late.reason


N_CONCURRENT = 160


def test_concurrent_programs_compile_to_the_interpreters_best():
    """ConGolog's `||`, `>>`, `||*` and interrupts (tests/generators/programs.py `concurrent_cases`): the
    statuses agree with the interpreter's, and the compiled optimum is its best over every execution."""
    tally: Counter = Counter()

    @fixed(N_CONCURRENT)
    @given(concurrent_cases())
    def concurrent(case):
        model = _model(case)
        objective = objective_of(model, case.objective)
        try:
            truth = best_value(model, objective, case.horizon, seconds=INTERPRET_SECONDS)
        except RecursionError:  # the interpreter nests a frame per `||*` step (reported, not this test's subject)
            tally["interpreter recursion"] += 1
            assume(False)
        assume(truth.complete)
        result = _compile(model, case, tally)
        if result is None:
            return
        tally[result.status] += 1
        if not result.bound_proven:
            assert result.status in ("feasible", "unknown", "unbounded"), result.message
            return
        if truth.value is None:
            assert result.status == "infeasible", result.message
            return
        if truth.value.value is None:
            assert result.status == "unbounded", result.message
            return
        assert result.status == "optimal" or (result.status == "feasible" and not truth.value.attained), result.message
        _assert_checked(model, result, case.horizon)
        if objective[0] != "none" and truth.value.attained:
            assert result.objective == truth.value.value
            tally["attained"] += 1

    concurrent()
    print(f"examples: {examples_run(tally)}; outcomes: {dict(tally)}")  # shown by pytest -s / -rP
    _assert_refusals_rare(tally, N_CONCURRENT)
    assert tally["attained"] >= 0.2 * examples(N_CONCURRENT), tally
