"""The compiler against the reference interpreter: on every example and corpus program, the compiled
optimum equals the best makespan over all executions the interpreter enumerates, and every compiled
schedule passes the trace checker."""
from __future__ import annotations

from pathlib import Path

import pytest
from tgolc.compiler.api import compile_file, load_model
from tgolc.compiler.semantics import ir
from tgolc.runtime.checker import check_schedule
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.retime import retime
from tgolc.runtime.semantics import Limits

ROOT = Path(__file__).resolve().parent.parent
PROGRAMS = sorted([ROOT / "examples" / "coffee.gol", ROOT / "examples" / "singing.gol",
                   *(ROOT / "tests" / "cases" / "programs").glob("*.gol")])  # the concurrent ones too


BOUND = 12  # executions are compared up to this many actions (some programs have infinitely many)


def _interpreted(path):
    result = interpret(load_model(path), all=True, limits=Limits(max_steps=BOUND), time_limit=60)
    assert not result.timed_out, f"{path.name}: the interpreter could not enumerate the executions"
    return result


@pytest.mark.parametrize("path", PROGRAMS, ids=lambda p: p.name)
def test_compiled_optimum_equals_best_interpreted_makespan(path):
    truth = _interpreted(path)
    horizon = BOUND if truth.cut else max([len(e.actions) for e in truth.executions], default=1) or 1
    result = compile_file(path, horizon=horizon)
    if not truth.executions:
        assert result.status == "infeasible"
        assert result.schedule is None
        return
    # chooseTimes fixes the earliest first action, which need not give the least makespan of an
    # execution (tests/cases/programs/lex_vs_makespan.gol): compare with each execution's exact optimum
    # (numeric arguments are free there, as the interpreter's pi over reals leaves them: numargs_fuel.gol)
    model = load_model(path)
    best = min(retime(model, [(a.name, _free_numbers(model, a)) for a in e.actions], ("makespan", None),
                      str(path)).objective for e in truth.executions)
    assert result.status == "optimal", result.message
    assert result.objective == best
    assert result.check is not None and result.check.valid
    assert check_schedule(load_model(path), result.schedule).valid


def _free_numbers(model, action) -> tuple:
    """An action's arguments as runtime.retime takes them, the numeric ones free (None)."""
    params = model.actions[action.name].params
    return tuple(None if p.sort == ir.NUMBER else str(x) for p, x in zip(params, action.args))


def test_coffee_default_horizon_finds_155_joe_bill_mary_sue():
    result = compile_file(ROOT / "examples" / "coffee.gol")
    assert result.status == "optimal"
    assert result.objective == 155
    gives = [(a.args[0], a.time) for a in result.schedule.actions if a.name == "giveCoffee"]
    assert [p for p, _ in gives] == ["joe", "bill", "mary", "sue"]
    assert gives[-1][1] == 155
    pickups = [a.time for a in result.schedule.actions if a.name == "pickupCoffee"]
    assert pickups[2] == 120


def test_singing_compiles_to_the_same_deliveries_with_singing_inside_each_trip():
    result = compile_file(ROOT / "examples" / "singing.gol")
    assert result.status == "optimal" and result.objective == 155
    names = [a.name for a in result.schedule.actions]
    for i, name in enumerate(names):
        if name == "startGo":
            assert names[i + 1: i + 4] == ["startSing", "endSing", "endGo"]


def test_objective_actions_and_none(tmp_path):
    coffee = ROOT / "examples" / "coffee.gol"
    assert compile_file(coffee, horizon=22, objective="actions").objective == 22
    assert compile_file(coffee, horizon=22, objective="none").status == "optimal"


def test_too_short_horizon_is_not_called_infeasible_outright():
    result = compile_file(ROOT / "examples" / "coffee.gol", horizon=10)
    assert result.status == "infeasible"
    assert not result.provably_bounded
    assert "within horizon 10" in result.message


def test_scip_agrees_with_highs():
    pytest.importorskip("pyscipopt")
    coffee = ROOT / "examples" / "coffee.gol"
    assert compile_file(coffee, horizon=22, solver="SCIP").objective == 155


# ---------------------------------------------------------------------------------------------- numeric parameters
def test_a_parameter_that_changes_along_a_tail_recursion_is_a_register():
    """q(T + 4) from q(0) once unrolled T = 0, 4, 8, ... into 200000 control states (issue 10, item 6)."""
    from tgolc.compiler.passes.ground import ground

    model = load_model(ROOT / "tests" / "cases" / "programs" / "recursion_parameter.gol")
    assert len(ground(model).nodes) < 30
    result = compile_file(model.path, horizon=3, time_limit=30)
    assert (result.status, result.objective) == ("optimal", 0) and result.check.valid


def test_a_parameter_a_test_decides_on_stays_unrolled_while_the_recursion_ends():
    """countdown(n - 1) under `if n > 0`: n = 3, 2, 1, 0 are control state, so the executions are provably bounded."""
    result = compile_file(ROOT / "tests" / "cases" / "programs" / "recursion.gol")
    assert result.status == "optimal" and result.provably_bounded and result.objective == 6


def test_a_tested_parameter_of_a_recursion_that_does_not_end_becomes_a_register():
    from tgolc.compiler.api import compile_model, load_model_text

    text = ("action a(t);\naction b(t);\n"
            "proc q(T) if T > 10 then a(now) else b(now) endif; { nil | q(T + 4) } endproc\nmain { q(0) }\n")
    result = compile_model(load_model_text(text, "tested.gol"), horizon=4, objective="actions", time_limit=30)
    assert (result.status, result.objective) == ("optimal", 1) and result.check.valid


@pytest.mark.parametrize("program, tail", [
    ("proc p(n) a(n); {nil | p(n + 1); b(now)} endproc\nmain { p(0) }", True),  # not in tail position: 5 states a level
    ("sort S = {s1, s2, s3, s4};\nfluent f: S { initially s1; = x after go(x, t); }\naction go(x: S, t);\n"
     "main { while true do pi x: S { go(x, now) } endwhile }", False),  # 36 states: 4 values of f, 4 bindings of x
])
def test_the_hint_about_non_tail_recursion_appears_only_when_it_applies(program, tail):
    from tgolc.compiler.api import load_model_text
    from tgolc.compiler.errors import CompileError
    from tgolc.compiler.passes.ground import ground

    model = load_model_text("action a(t);\naction b(t);\n" + program + "\n", "big.gol")
    with pytest.raises(CompileError) as e:
        ground(model, max_nodes=30)
    assert ("tail" in e.value.hint) == tail, e.value.hint


# ---------------------------------------------------------------------------------------------- deep return stacks
# issue 14: non-tail recursion deeper than 64 return frames was refused even within a finite horizon
@pytest.mark.parametrize("case_id", ["deep_recursion", "deep_stack"])
def test_a_return_stack_deeper_than_64_frames_compiles_within_the_horizon(case_id):
    from tests.cases import BY_ID

    case = BY_ID[case_id]
    result = compile_file(case.program, horizon=case.horizon, time_limit=300)
    assert (result.status, result.objective) == ("optimal", case.best_makespan), result.message
    assert result.check.valid
    # states too deep to end within the horizon were left out: no claim beyond it
    assert not result.provably_bounded and f"among executions of at most {case.horizon} actions" in result.message


def test_without_a_horizon_a_deep_stack_is_grounded_for_the_executions_deepening_reaches():
    from tgolc.compiler.pipeline import DEEP_STACK_HORIZON

    result = compile_file(ROOT / "tests" / "cases" / "programs" / "deep_recursion.gol", time_limit=300)
    assert (result.status, result.objective) == ("optimal", 100), result.message
    assert f"among executions of at most {DEEP_STACK_HORIZON} actions" in result.message and not result.provably_bounded


def test_a_stack_cut_by_the_horizon_never_proves_there_is_no_execution():
    """deep_stack needs 131 actions; within 100 the cut automaton is finite and acyclic, which alone would
    'prove' that the program has no execution at all."""
    result = compile_file(ROOT / "tests" / "cases" / "programs" / "deep_stack.gol", horizon=100, time_limit=300)
    assert result.status == "infeasible" and not result.provably_bounded, result.message
    assert "no execution within horizon 100" in result.message and "longer executions may exist" in result.message


def test_a_cut_automaton_says_so_and_a_shallow_one_does_not():
    from tgolc.compiler.passes.ground import ground

    model = load_model(ROOT / "tests" / "cases" / "programs" / "deep_stack.gol")
    assert ground(model, horizon=140).within == 140
    assert ground(load_model(ROOT / "tests" / "cases" / "programs" / "recursion.gol"), horizon=2).within is None


@pytest.mark.parametrize("program, horizon, words", [
    ("proc p a(now) | {p; ?(true)} endproc\nmain { p }", 50, "no action between the calls and their returns"),
    ("proc p a(now) | {b(now); p; b(now)} endproc\nmain { p }", None, "without a horizon"),
    ("proc p a(now) | {b(now); p; b(now)} endproc\nmain { p || a(now) }", 200, "inside a concurrent program"),
])
def test_a_return_stack_no_horizon_bounds_is_refused_at_its_place(program, horizon, words):
    from tgolc.compiler.api import load_model_text
    from tgolc.compiler.errors import CompileError
    from tgolc.compiler.passes.ground import ground

    model = load_model_text("action a(t);\naction b(t);\n" + program + "\n", "deep.gol")
    with pytest.raises(CompileError) as e:
        ground(model, horizon=horizon)
    assert "more than 64 levels deep" in e.value.message and words in e.value.message, e.value.message
    assert e.value.span is not None


def test_the_fewest_actions_of_procedures_and_before_calls():
    """p: a; {nil | p}; b needs 2 (a, b); the frame of its inner call stands for the a before it. r never ends."""
    from tgolc.compiler.api import load_model_text
    from tgolc.compiler.passes.horizon import INF, actions_before_calls, fewest_actions
    from tgolc.compiler.semantics import ir

    text = ("action a(t);\naction b(t);\nproc p a(now); {nil | p}; b(now) endproc\n"
            "proc r a(now); r; b(now) endproc\nmain { a(now); p; b(now) }\n")
    model = load_model_text(text, "fewest.gol")
    fewest = fewest_actions(model)
    assert fewest == {"p": 2, "r": INF}
    before = actions_before_calls(model, fewest)
    body = model.procs["p"].body.items  # a(now); {nil | p}; b(now)
    assert before[id(body[2])] == 1
    main = model.main.items if isinstance(model.main, ir.Seq) else ()
    assert before[id(main[2])] == 1


# ---------------------------------------------------------------------------------------------- solver tolerances
STRICT_COUNT = """fluent cnt: number { initially 0; = cnt + 1 after a(t); }
fluent cost: number { initially 0; = cost + 3 after a(t); }
action a(t);
action b(t) poss cnt < 3;
proc q(T) { nil | nil }; a(now); { nil | q(now + 4) } endproc
maximize cost;
main { q(now); b(now) }
"""


@pytest.mark.parametrize("solver", ["HIGHS", "SCIP"])
def test_a_strict_inequality_on_an_integer_counter_is_exact(solver):
    """SCIP's binaries at 1 - 1e-6 let cnt = 2.9999 pass `cnt < 3` (a margin of 1e-4): an internal error, as the
    exact semantics cannot execute a, a, a, b (issue 10, item 4). cnt is an integer, so the row is cnt <= 2."""
    from tgolc.compiler.api import compile_model, load_model_text

    if solver == "SCIP":
        pytest.importorskip("pyscipopt")
    result = compile_model(load_model_text(STRICT_COUNT, "strict_count.gol"), horizon=5, solver=solver)
    assert (result.status, result.objective) == ("optimal", 6) and result.check.valid
    assert "rejected_answers" not in result.stats


def test_an_answer_the_exact_semantics_rejects_is_cut_off_and_the_model_solved_again(monkeypatch):
    """With the real-valued margin for `cnt < 3`, SCIP's first answer is a, a, a, b: it is excluded by a cut, the
    model solved again with tight tolerances, and the result says so."""
    from tgolc.compiler.api import compile_model, load_model_text
    from tgolc.compiler.backends.milp import encode

    pytest.importorskip("pyscipopt")
    monkeypatch.setattr(encode, "strict_margin", lambda lin, fractional, model: encode.EPS)
    result = compile_model(load_model_text(STRICT_COUNT, "strict_count.gol"), horizon=5, solver="SCIP")
    assert (result.status, result.objective) == ("optimal", 6) and result.check.valid
    if result.stats.get("rejected_answers"):
        assert "a, a, a, b" in result.message and "excluded by a cut" in result.message, result.message


def test_the_margin_of_a_strict_row():
    from fractions import Fraction

    from tgolc.compiler.api import load_model_text
    from tgolc.compiler.backends.milp.encode import EPS, fractional_fluents, strict_margin
    from tgolc.compiler.passes.ground import ground
    from tgolc.compiler.semantics.automaton import NOW, FluentSymbol
    from tgolc.compiler.semantics.linear import Lin

    aut = ground(load_model_text(STRICT_COUNT.replace("cost + 3", "cost + 1/2"), "m.gol"))
    fractional = fractional_fluents(aut)
    assert fractional == {("cost", ())}
    cnt, cost = Lin.var(FluentSymbol("cnt", ())), Lin.var(FluentSymbol("cost", ()))
    assert strict_margin(cnt - Lin.num(3), fractional, aut.model) == 1.0  # cnt < 3: cnt <= 2
    assert strict_margin(cnt.scale(2) - Lin.num(Fraction(5, 2)), fractional, aut.model) == 0.5  # 2 cnt <= 2
    assert strict_margin(cost - Lin.num(3), fractional, aut.model) == EPS
    assert strict_margin(cnt - Lin.var(NOW), fractional, aut.model) == EPS


# ---------------------------------------------------------------------------------------------
# issue #10: `optimal` and `infeasible` are proofs, or they are not said
def _text(program: str):
    from tgolc.compiler.api import load_model_text
    return load_model_text(program, "p.gol")


def _compile_text(program: str, **options):
    from tgolc.compiler.api import compile_model
    return compile_model(_text(program), **options)


DEEPENING_LOOP = ROOT / "tests" / "cases" / "found" / "deepening_loop.gol"


def test_a_deepened_answer_without_a_proof_is_feasible_best_within_its_horizon():
    """Item 1: deepening used to stop at horizon 1 with a(10) and call it optimal; the loop's branch ends at 2."""
    result = compile_file(DEEPENING_LOOP)
    assert result.status == "feasible" and result.objective == 2, result.message
    assert result.message.startswith(f"best within horizon {result.horizon}:"), result.message
    assert result.schedule.status == "feasible" and result.check.valid
    assert compile_file(DEEPENING_LOOP, horizon=4).status == "optimal"  # within a stated horizon: a proof


def test_a_deepened_answer_is_optimal_when_longer_executions_cannot_end_earlier():
    # horizon 1: a(1); every execution with 2 actions or more ends at 5 or later (time never goes back)
    result = _compile_text("action a(t); action b(t);\nmain { a(1) | { b(5); b(now)* } }\n")
    assert result.status == "optimal" and result.objective == 1, result.message
    assert "end no earlier than 5" in result.message, result.message
    # the same for `minimize now`, and for the fewest actions (a longer execution has more)
    assert _compile_text("action a(t); action b(t);\nminimize now;\nmain { a(1) | { b(5); b(now)* } }\n").status == "optimal"
    loop = "action a(t); action b(t); action c(t);\nmain { a(10) | { b(1); c(now)*; c(2) } }\n"
    assert _compile_text(loop, objective="actions").status == "optimal"
    # a numeric objective has no such argument
    counted = ("action a(t); action b(t);\nfluent n: number { initially 0; = n + 1 after b(t); }\n"
               "maximize n;\nmain { a(1) | { b(5); b(now)* } }\n")
    assert _compile_text(counted).status == "feasible"


def test_the_json_status_of_a_deepened_answer(tmp_path):
    import json

    from tests.support import run_cli
    run = run_cli("compile", str(DEEPENING_LOOP), "--json")
    assert run.status == 0, run
    doc = json.loads(run.out)
    doc = doc[0] if isinstance(doc, list) else doc
    assert doc["status"] == "feasible" and doc["objective"]["value"] == "2", doc


SCALED = ROOT / "tests" / "cases" / "found" / "scaled_now.gol"


@pytest.mark.parametrize("encoding", ["auto", "steps", "arcs"])
@pytest.mark.parametrize("horizon", [None, 7])
def test_times_that_scale_now_are_bounded_by_propagation(encoding, horizon):
    """Item 2: the model's time bound ignored 2 * now + 1, and the compiler proved a false 'no execution'."""
    result = compile_file(SCALED, horizon=horizon, encoding=encoding)
    assert result.status == "optimal" and result.objective == 127, result.message
    assert result.check.valid


def test_a_time_bound_that_is_not_proven_proves_nothing():
    """3 * now + 1 through registers: no argument of compiler/passes/timebounds.py holds for twelve steps
    (the subdeterminant bound passes what the solvers can represent), the rule of thumb's box is too
    small for the twelfth action (at 265720), and 'no execution' would be false."""
    from tgolc.runtime.interpreter import interpret
    step = "pi y [ ?(y >= 3 * now + 1); a(y) ]"
    program = "action a(t);\nmain { " + "; ".join([step] * 12) + " }\n"
    assert interpret(_text(program)).executions  # an execution exists
    result = _compile_text(program)
    assert result.status == "unknown" and not result.bound_proven, result.message
    assert "assumed, not proven" in result.message and "no execution" not in result.message.split(":")[0]


@pytest.mark.parametrize("steps, makespan", [(2, 4), (7, 1093)])
def test_rows_over_three_unknowns_are_bounded_by_their_subdeterminants(steps, makespan):
    """`y >= 3 * now + 1` is no difference row; the subdeterminant argument (Hadamard's inequality over
    the integer rows) proves a box for a few steps, so the optimum (3^k - 1) / 2 is proven."""
    from tgolc.compiler.passes.timebounds import time_bound
    step = "pi y [ ?(y >= 3 * now + 1); a(y) ]"
    text = "action a(t);\nmain { " + "; ".join([step] * steps) + " }\n"
    result = _compile_text(text)
    assert result.status == "optimal" and result.objective == makespan and result.bound_proven, result.message
    assert result.check.valid
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.ground import ground
    bound = time_bound(compress(ground(_text(text))), 1)
    assert bound.proven and bound.ray > 1 and bound.margin == 0.0


def test_the_time_bound_of_the_examples_is_proven():
    """For 12 steps; the programs whose rows relate three unknowns (numeric arguments over unknowns in
    effects) for the horizon of their corpus case: the subdeterminant argument grows with the steps; so
    the deep stacks (they need it to be grounded)."""
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.ground import ground
    from tgolc.compiler.passes.timebounds import time_bound

    from tests.cases import CASES
    horizon = {c.program: c.horizon for c in CASES if {"numeric-args-unknown", "deep-stack"} & set(c.features)}
    for path in PROGRAMS:  # a return stack deeper than 64 frames is grounded within the horizon only
        h = horizon.get(path, 12)
        assert time_bound(compress(ground(load_model(path), horizon=h)), h).proven, path.name


@pytest.mark.parametrize("program, value", [
    ("maximize now;\nmain { pi t { ?(t <= 7); a(t) } }", 7),
    ("minimize 10 - now;\nmain { pi t { ?(t <= 7); a(t) } }", 3),
])
def test_an_objective_that_rewards_a_later_end_gets_the_step_encoding(program, value):
    """Item 3: `auto` chose the arc encoding, which cannot express it (internal error: ValueError)."""
    from tgolc.compiler.errors import UsageError
    text = "action a(t);\n" + program + "\n"
    result = _compile_text(text)
    assert result.status == "optimal" and result.objective == value and result.stats["encoding"] == "steps"
    with pytest.raises(UsageError, match="arc encoding does not apply: the objective .* rewards a later end"):
        _compile_text(text, encoding="arcs")


def test_an_unbounded_objective_is_reported_as_unbounded():
    result = _compile_text("action a(t);\nmaximize now;\nmain { pi t { ?(t >= 7); a(t) } }\n")
    assert result.status == "unbounded" and result.schedule.status == "unbounded", result.message
    assert result.message.startswith("unbounded: the objective has no maximum"), result.message
    assert result.check.valid
    bounded = _compile_text("action a(t);\nmaximize now;\nmain { pi t { ?(t >= 7 and t <= 9); a(t) } }\n")
    assert bounded.status == "optimal" and bounded.objective == 9


def test_an_unbounded_path_is_found_when_a_bounded_one_has_a_large_value():
    """The MILP's box is wide enough that an unbounded path beats every bounded one (TimeBound.box)."""
    program = "action a(t); action b(t);\nmaximize now;\nmain { a(30) | pi t { ?(t >= 1); b(t) } }\n"
    result = _compile_text(program)
    assert result.status == "unbounded" and result.schedule.actions[0].name == "b", result.message


def test_a_strict_gap_below_the_margin_is_not_a_proof_of_no_execution():
    """Strict inequalities get a margin of 1e-4 in the MILP; an execution with x in (0, 1/100000) exists
    (the interpreter runs it), so the margin's infeasible model must not say 'no execution': the closure
    (margin 0), its answer re-timed exactly, finds it, with the infimum 0 that no schedule attains."""
    from tgolc.runtime.interpreter import interpret
    narrow = "action a(t);\nmain { pi x [ ?(x > 0 and x < 1/100000); a(x) ] }\n"
    assert interpret(_text(narrow)).executions
    for encoding in ("arcs", "steps"):
        result = _compile_text(narrow, encoding=encoding)
        assert result.status == "feasible" and not result.attained, result.message
        assert "the infimum 0 is not attained" in result.message
        assert 0 < result.objective < 0.00001
    empty = _compile_text("action a(t);\nmain { pi x [ ?(x > 0 and x < 0); a(x) ] }\n")
    assert empty.status == "infeasible", empty.message  # whole numbers: the margin is proven to lose nothing


# ---------------------------------------------------------------------------------------------
# issue #11: each analysis runs once per compile
def test_each_analysis_of_the_automaton_runs_once_per_compile(monkeypatch):
    """The once-groups, the execution-length bounds and the arc encoding's reading used to be
    recomputed by every reader (up to 7 times per compile): now they are kept on the automaton."""
    from collections import Counter

    from tgolc.compiler.backends.milp import arcform
    from tgolc.compiler.passes import horizon

    calls: Counter = Counter()
    for module, name in ((horizon, "_once_edges"), (horizon, "_action_bounds"), (arcform, "_arc_analysis")):
        real = getattr(module, name)

        def counted(*args, _real=real, _name=name):
            calls[(_name, args[1:])] += 1
            return _real(*args)
        monkeypatch.setattr(module, name, counted)
    for program, expected in ((ROOT / "examples" / "coffee.gol", 155), (ROOT / "tests" / "cases" / "found" / "deepening_loop.gol", 2)):
        calls.clear()
        result = compile_file(program)
        assert result.objective == expected
        assert calls and max(calls.values()) == 1, calls


# an `optimal` where the strict inequalities' margin (encode.EPS = 1e-4) is not proven harmless is confirmed by the
# model without it (the closure); the corpus' margin_attained and margin_infimum cover its first two outcomes
NARROW_MAX = """action a(t) poss t < 5 and t >= 0;
action b(t) poss t <= 4.99995 and t >= 0;
main { pi t [ a(t) ] | pi t [ b(t) ] }
maximize now;
"""
EMPTY_WINDOW = """action a(t) poss t < 5.00001 and t > 5.00001;
action b(t) poss t >= 7;
main { pi t [ a(t) ] | pi t [ b(t) ] }
"""


def test_a_supremum_the_margin_hid_is_not_attained():
    from fractions import Fraction

    from tgolc.compiler.api import compile_model, load_model_text

    result = compile_model(load_model_text(NARROW_MAX, "narrow_max.gol"), encoding="steps")
    assert result.status == "feasible" and "the supremum 5 is not attained" in result.message, result.message
    assert result.objective == Fraction(99999, 20000) and result.check.valid


@pytest.mark.parametrize("encoding", ["arcs", "steps"])
def test_a_closure_answer_that_is_no_execution_is_cut_off(encoding):
    """Without the margin, a(5.00001) is a solution of the model, not an execution (t < 5.00001 < t): it is cut
    off, and the closure solved again has b(7), the answer's value, so the answer is the optimum."""
    from tgolc.compiler.api import compile_model, load_model_text

    result = compile_model(load_model_text(EMPTY_WINDOW, "empty_window.gol"), encoding=encoding)
    assert (result.status, result.objective) == ("optimal", 7) and result.check.valid
    assert "rejected_answers" not in result.stats  # the closure's answers are not the solver's answers


def test_a_closure_that_cannot_be_solved_leaves_the_answer_feasible(monkeypatch):
    """When the closure gives up (here after its first rejected answer), nothing confirms the answer."""
    from tgolc.compiler.api import compile_model, load_model_text
    from tgolc.compiler.backends.milp import backend

    monkeypatch.setattr(backend, "MAX_REJECTED", 0)
    result = compile_model(load_model_text(EMPTY_WINDOW, "empty_window.gol"))
    assert (result.status, result.objective) == ("feasible", 7) and result.check.valid
    assert "without that margin the model was not solved to optimality" in result.message, result.message


DETERMINISTIC = [ROOT / "examples" / "coffee.gol", ROOT / "tests" / "cases" / "programs" / "tail_numeric_param.gol"]


@pytest.mark.parametrize("path", DETERMINISTIC, ids=lambda p: p.name)
def test_the_emitted_model_is_the_same_in_every_run(path, tmp_path):
    """Two compiles of one program in fresh processes (different hash seeds) write the identical LP
    file: register names and the order of columns and rows do not depend on object ids or on set order."""
    import os
    import subprocess
    import sys

    texts = []
    for seed in ("1", "2"):
        out = tmp_path / f"m{seed}.lp"
        env = {**os.environ, "PYTHONHASHSEED": seed}
        subprocess.run([sys.executable, "-m", "tgolc", "compile", str(path), "--emit-model", str(out)],
                       env=env, capture_output=True, text=True, check=True, cwd=tmp_path)
        texts.append(out.read_text())
    assert texts[0] == texts[1]


def test_a_quantifier_that_reads_no_object_fluent_is_evaluated_once_for_every_object_state(monkeypatch):
    """startGo's `not some l, l' (going(l, l'))` has (locations)^2 cases and does not depend on where
    the robot is: grounding evaluated it again for every value of robotLocation (44% of a 32-person
    coffee compile); it is now evaluated once. A quantifier that reads an object fluent still is
    evaluated per object state (its answers differ)."""
    from collections import Counter

    from tgolc.compiler.api import load_model_text
    from tgolc.compiler.passes.ground import ground
    from tgolc.compiler.semantics.evaluate import Evaluator

    calls: Counter = Counter()
    real = Evaluator.none_of

    def counted(self, q, env, state):
        calls[q.span.line if q.span else None] += 1
        return real(self, q, env, state)
    monkeypatch.setattr(Evaluator, "none_of", counted)
    ground(load_model(ROOT / "examples" / "coffee.gol"))
    assert calls and max(calls.values()) == 1, calls

    text = """sort L = {a, b};
fluent at: L { initially a; = l after go(l, t); }
fluent seen(l: L) { true after look(l, t); }
action go(l: L, t) poss at != l;
action look(l: L, t) poss not (some m (seen(m) and m = at));
main { look(a, 1); go(b, 2); look(b, 3) }
"""
    calls.clear()
    aut = ground(load_model_text(text, "m.gol"))
    assert sum(calls.values()) == 2, calls  # at = a and at = b: different answers
    guards = {str(e.guard) for n in aut.nodes for e in n.acts if e.action.action.name == "look"}
    assert len(guards) == 2, guards


def test_an_execution_behind_the_margin_with_no_objective_is_optimal():
    """With `--objective none` any execution is optimal: the one the closure finds behind the strict
    margin too (found by the long differential run: it read 'feasible, a smaller none may exist')."""
    for encoding in ("arcs", "steps"):
        result = compile_file(ROOT / "tests" / "cases" / "found" / "margin_hidden.gol", objective="none",
                              encoding=encoding)
        assert result.status == "optimal", result.message
        assert result.check.valid


# ---------------------------------------------------------------------------------------------- re-timing hints
# The solver's answer names the objects its pi and test variables take (automaton.Decoded.scopes); the exact
# re-timing follows those bindings (runtime.search.Hints) and searches every branch only if they fail.
def _recorded_retimes(monkeypatch, path, **options):
    """Compile `path`, recording every exact re-timing the compile asks for: (its arguments, its result)."""
    import tgolc.runtime.retime as retime_module

    calls, plain = [], retime_module.retime

    def recording(*args, **kwargs):
        found = plain(*args, **kwargs)
        calls.append((args, kwargs, found))
        return found

    monkeypatch.setattr(retime_module, "retime", recording)
    result = compile_file(path, **options)
    monkeypatch.setattr(retime_module, "retime", plain)
    return result, calls


def _hinted_cases():
    from tests.cases import COMPILED_CASES
    return [c for c in COMPILED_CASES if c.status == "execution"]


@pytest.mark.parametrize("case", _hinted_cases(), ids=str)
def test_a_hinted_retiming_has_the_optimum_of_every_branch(monkeypatch, case):
    """On every corpus program with an execution, each re-timing along the solver's bindings gives the value,
    the attainment and the open bound that the search over every branch of the sequence gives."""
    result, calls = _recorded_retimes(monkeypatch, case.program, horizon=case.horizon)
    assert result.schedule is not None and result.check.valid
    for args, kwargs, found in calls:
        if found is None or not found.hinted:
            continue
        full = retime(*args, **{**kwargs, "hints": None})
        assert full is not None and not full.hinted
        assert (found.objective, found.attained, found.bound) == (full.objective, full.attained, full.bound)


def test_the_coffee_answer_is_retimed_along_its_bindings_and_checked_along_that_derivation(monkeypatch):
    from tgolc.runtime.checker import _follows

    from tests.cases import BY_ID

    result, calls = _recorded_retimes(monkeypatch, BY_ID["coffee"].program)
    hinted = [found for _, kwargs, found in calls if kwargs.get("hints")]
    assert hinted and all(found.hinted for found in hinted), "the solver's bindings are followed"
    assert (result.status, result.objective) == ("optimal", 155)
    trace = [(a.name, a.args, a.time) for a in result.schedule.actions]
    limits = Limits(max_steps=len(trace) + 1)
    sched = result.schedule
    assert sched.hints is not None and _follows(result.model, trace, limits, sched.derivation, None, sched.hints)
    assert result.check.valid


def _wrong_hints(scopes, model) -> list[tuple]:
    """Hints that are not the solver's: every object moved to the next one of the program, every object an
    unknown name, and one action's bindings given to every action."""
    objects = [str(o) for o in model.objects]
    nxt = {o: objects[(i + 1) % len(objects)] for i, o in enumerate(objects)}
    first = next((s for s in scopes if s), ())
    return [tuple(tuple((site, nxt[obj]) for site, obj in s) for s in scopes),
            tuple(tuple((site, "no_such_object") for site, _ in s) for s in scopes),
            tuple(first for _ in scopes)]


@pytest.mark.parametrize("case_id", ["coffee", "pi_relation", "pi_sort"])
def test_a_wrong_hint_falls_back_to_every_branch_and_gives_the_same_schedule(monkeypatch, case_id):
    from tests.cases import BY_ID

    result, calls = _recorded_retimes(monkeypatch, BY_ID[case_id].program, horizon=BY_ID[case_id].horizon)
    args, kwargs, found = next(c for c in calls if c[1].get("hints"))
    full = retime(*args, **{**kwargs, "hints": None})
    assert found.hinted
    for k, wrong in enumerate(_wrong_hints(kwargs["hints"], result.model)):
        again = retime(*args, **{**kwargs, "hints": wrong})
        assert again is not None and check_schedule(result.model, again.schedule).valid
        if k == 1:  # no object has that name: no branch agrees, so every branch is searched
            assert not again.hinted
        if not again.hinted:  # a wrong hint that still performs the sequence times its own branches
            assert (again.schedule, again.objective, again.attained) == (full.schedule, full.objective, full.attained)


def test_a_failed_bounding_lp_prunes_nothing(monkeypatch):
    """When HiGHS gives no answer to the time-bound LPs (numerical trouble), no edge may be taken for
    infeasible: once such an answer gave a TypeError, and `[None] * n` (every edge infeasible) was
    the fallback when the feasible blocks did not solve together."""
    from tgolc.compiler.passes import timebounds

    monkeypatch.setattr(timebounds, "_run", lambda h: None)
    result = compile_file(ROOT / "tests" / "cases" / "programs" / "windows.gol")
    assert result.status != "infeasible", result.message
    assert result.schedule is not None and result.check is not None and result.check.valid


def test_numbers_out_of_highs_range_are_a_clear_error(tmp_path):
    """Times that triple at every level of a deep recursion pass 1e19: HiGHS refuses the model (and
    then says it is empty); that is a solver error with its reason, not an internal error. With
    `3 * now + 3` the deep chains' times start past the (assumed) time bound, so bound propagation
    proves them impossible inside the model's box and drops them (timebounds.plainly_infeasible):
    no number is out of range, and the answer is `unknown` (the bound is assumed, so nothing is
    proven); with `3 * now - 3` they fit in the box and stay."""
    from tgolc.compiler.errors import SolverError
    from tgolc.compiler.result import Status

    program = ("action lift(t);\naction move(t);\n"
               "proc p(n) ?(n = 0) | { lift(now); p(n - 1); move(MOVE) } endproc\n"
               "main { p(70) }\n")
    path = tmp_path / "grow.gol"
    path.write_text(program.replace("MOVE", "3 * now - 3"))
    with pytest.raises(SolverError, match="refused the model"):
        compile_file(path, horizon=141)
    path.write_text(program.replace("MOVE", "3 * now + 3"))
    r = compile_file(path, horizon=141)
    assert r.status == Status.UNKNOWN and not r.bound_proven


def test_a_compile_through_the_api_raises_the_collectors_thresholds_and_restores_them(monkeypatch):
    """Regression (issue 12): with the collector's default thresholds a large compile spent a tenth of its
    CPU time traversing the objects grounding keeps alive; only the command line raised them. Now the
    pipeline does, for every caller, and puts the caller's back afterwards."""
    import gc

    from tgolc.compiler import pipeline
    seen = []
    ground = pipeline.automaton

    def automaton(*args, **kwargs):
        seen.append(gc.get_threshold())
        return ground(*args, **kwargs)
    monkeypatch.setattr(pipeline, "automaton", automaton)
    before = gc.get_threshold()
    try:
        gc.set_threshold(700, 10, 10)
        r = compile_file(ROOT / "examples" / "coffee.gol")
        assert r.status.value == "optimal" and seen == [pipeline.COLLECTOR_THRESHOLDS]
        assert gc.get_threshold() == (700, 10, 10)
    finally:
        gc.set_threshold(*before)


def test_the_collector_is_left_as_the_caller_set_it():
    """A disabled collector (threshold 0) stays disabled; thresholds higher than the pipeline's stay; a
    caller (another thread) that changes them during the work keeps its own; nested uses restore once."""
    import gc

    from tgolc.compiler.pipeline import COLLECTOR_THRESHOLDS, few_collections
    before = gc.get_threshold()
    try:
        gc.set_threshold(0, 10, 10)
        with few_collections():
            assert gc.get_threshold() == (0, 10, 10)
        higher = (COLLECTOR_THRESHOLDS[0] * 2, 10, 10)
        gc.set_threshold(*higher)
        with few_collections():
            assert gc.get_threshold() == (higher[0], COLLECTOR_THRESHOLDS[1], COLLECTOR_THRESHOLDS[2])
        assert gc.get_threshold() == higher
        gc.set_threshold(700, 10, 10)
        with few_collections():
            with few_collections():
                assert gc.get_threshold() == COLLECTOR_THRESHOLDS
            assert gc.get_threshold() == COLLECTOR_THRESHOLDS
            gc.set_threshold(5000, 10, 10)  # the caller's change, meanwhile
        assert gc.get_threshold() == (5000, 10, 10)
    finally:
        gc.set_threshold(*before)
