"""Numeric action arguments besides the time (`action move(d: number, t)`, issue 14 item 1): the
resolver, the interpreter (exact: an argument is a linear term over the store's unknowns, chosen
after the times), the checker (a schedule's argument is matched exactly) and the compiler (an
argument over unknowns is a term over the MILP's columns; compiler/passes/numargs.py). The corpus case `numeric_args` (tests/cases) runs through every layer's tests as well."""
from __future__ import annotations

import json
from fractions import Fraction

import pytest
from tgolc.compiler.api import compile_file, compile_model, continue_model, load_model, load_model_text, load_program
from tgolc.compiler.errors import CompileError, ResolveError
from tgolc.compiler.passes.ground import ground
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.automaton import residual_symbols
from tgolc.runtime.checker import check_schedule
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.monitor import Monitor
from tgolc.runtime.trace import Schedule, TimedAction

from tests.support import run_cli

TANK = """
fluent fuel: number { initially 10; = fuel - d after burn(d, t); }
action burn(d: number, t) poss d >= 1 and d <= fuel;
"""


def _first(text: str):
    result = interpret(load_model_text(text))
    assert result.executions, result.explanation()
    return result.executions[0]


@pytest.mark.parametrize("sort", ["number", "real", "time"])
def test_a_numeric_parameter_is_resolved_with_the_numeric_sort(sort):
    model = load_model_text(f"action burn(d: {sort}, t);\nmain {{ burn(1, 0) }}\n")
    (d,) = model.actions["burn"].params
    assert d.sort == ir.NUMBER and d.role == "param"


def test_a_numeric_argument_of_an_effect_pattern_must_be_a_fresh_variable():
    text = "fluent fuel: number { initially 10; = fuel - 2 after burn(2, t); }\naction burn(d: number, t);\nmain { burn(2, 0) }\n"
    with pytest.raises(ResolveError) as e:
        load_model_text(text)
    assert "the numeric argument `d` of an effect's action is a new variable" in e.value.message
    assert (e.value.span.line, e.value.span.column) == (1, 59)


def test_pi_over_reals_binds_an_argument_exactly_and_least_after_the_times():
    ex = _first(TANK + "main { pi d [ ?(3 * d >= 7); burn(d, 2) ]; ?(fuel <= 8) }\n")
    assert ex.schedule.actions == [TimedAction("burn", ("7/3",), Fraction(2))]
    assert ex.schedule.to_json()["actions"] == [{"name": "burn", "args": ["7/3"], "time": "2"}]


def test_an_argument_constrained_later_by_a_precondition_is_chosen_with_the_later_constraint():
    # the first burn leaves fuel 10 - d; the second needs 6 of it: d <= 4, and d >= 4 from the test
    ex = _first(TANK + "main { pi d [ ?(d >= 4 - now); burn(d, now) ]; burn(6, now + 1) }\n")
    assert [(a.args, a.time) for a in ex.schedule.actions] == [(("4",), 0), (("6",), 1)]


def test_an_argument_that_fixes_a_time_and_a_time_that_fixes_an_argument():
    ex = _first(TANK + "main { pi d [ ?(d >= 2); burn(d, now + d) ]; pi t [ ?(t >= 5); burn(t - 3, t) ] }\n")
    assert [(a.args, a.time) for a in ex.schedule.actions] == [(("2",), 2), (("2",), 5)]


def test_the_objective_over_an_argument_is_optimised_by_interpret_all():
    result = interpret(load_model_text(TANK + "minimize fuel;\nmain { pi d [ ?(d <= 4); burn(d, 1) ] }\n"), all=True)
    (ex,) = result.executions
    assert ex.schedule.actions[0].args == ("1",) and ex.schedule.objective == ("minimize", Fraction(9))
    assert result.best()[1].bound == 6  # the best burn is d = 4


def _check(text: str, steps):
    model = load_model_text(text)
    return check_schedule(model, Schedule([TimedAction(n, a, Fraction(t)) for n, a, t in steps]))


def test_the_checker_matches_a_numeric_argument_exactly():
    text = TANK + "main { pi d [ ?(d >= 2 and d <= 3); burn(d, now) ] }\n"
    assert _check(text, [("burn", ("5/2",), "0")]).valid
    assert _check(text, [("burn", ("2.5",), "0")]).valid
    wrong = _check(text, [("burn", ("7/2",), "0")])
    assert not wrong.valid and wrong.kind == "constraint" and wrong.index == 1
    assert "the given time or arguments violate" in wrong.reason
    bad = _check(text, [("burn", ("lots",), "0")])
    assert not bad.valid and bad.kind == "mismatch" and "`lots` is not a number" in bad.reason


def test_an_observed_exogenous_action_with_a_numeric_argument():
    text = TANK + "exogenous action leak(q: number, t) poss q <= fuel;\n" \
                  "fluent lost: number { initially 0; = lost + q after leak(q, t); }\n" \
                  "main { burn(1, 0); burn(1, now + 1); ?(lost <= 4) }\n"
    ok = _check(text, [("burn", ("1",), "0"), ("leak", ("4",), "1"), ("burn", ("1",), "2")])
    assert ok.valid, ok.reason
    drained = _check(text, [("burn", ("1",), "0"), ("leak", ("5",), "1"), ("burn", ("1",), "2")])
    assert not drained.valid  # 5 lost: the test fails
    flood = _check(text, [("burn", ("1",), "0"), ("leak", ("20",), "1"), ("burn", ("1",), "2")])
    assert not flood.valid and flood.kind == "precondition" and flood.index == 2  # q <= fuel = 9
    bad = _check(text, [("burn", ("1",), "0"), ("leak", ("x",), "1"), ("burn", ("1",), "2")])
    assert not bad.valid and bad.kind == "mismatch"


def test_an_argument_over_unknowns_compiles_and_the_retiming_chooses_it(tmp_path):
    # the program the compiler refused until it encoded such arguments (d: a pi over reals)
    text = TANK + "action wait(t);\nmain { wait(0);\n  pi d [ ?(d >= 2); burn(d, 1) ] }\n"
    path = tmp_path / "tank.gol"
    path.write_text(text)
    run = run_cli("compile", path, "--json")
    assert run.status == 0, run.err
    doc = json.loads(run.out)
    assert doc["status"] == "optimal" and doc["objective"]["value"] == "1"
    assert doc["actions"][-1] == {"name": "burn", "args": ["2"], "time": "1"}  # the least d, after the times
    maxed = compile_file(path, objective="minimize fuel")
    assert maxed.status == "optimal" and maxed.objective == 0 and maxed.schedule.actions[-1].args == ("10",)
    assert maxed.check.valid


# a register that only an effect reads, two steps after its pi: liveness must carry it there (the MILP
# left it free, and minimised fuel = 10 - d to -63 with d at the box's edge, while d <= fuel - 7 = 3)
CARRIED = """fluent fuel: number { initially 10; = fuel - d after burn(d, t); }
action burn(d: number, t);
action a(t);
action b(t);
minimize fuel;
main { pi d [ ?(d >= 2 and d <= fuel - 7); a(now + 1); [a(now + 1) | b(now + 2)]; burn(d, now + 1) ] }
"""


@pytest.mark.parametrize("encoding", ["steps", "auto"])
def test_a_register_only_an_effect_reads_is_carried_to_its_step(encoding):
    result = compile_model(load_model_text(CARRIED), encoding=encoding)
    assert result.status == "optimal" and result.objective == 7, result.message
    assert result.milp_objective == pytest.approx(7)
    assert [a.args for a in result.schedule.actions][-1] == ("3",)


def test_liveness_counts_the_registers_of_arguments_and_effects():
    aut = ground(load_model_text(CARRIED))
    (burn,) = [e for n in aut.nodes for e in n.acts if e.action.name == "burn"]
    (d,) = [r for r in aut.registers if r.var.name == "d"]
    assert d in aut.nodes[burn.src].registers
    assert d not in residual_symbols(burn.guard) and d not in burn.time.coeffs  # read by the effect only


@pytest.mark.parametrize("objective, value, args", [
    ("maximize fuel", 14, ("6", "4")),  # walk the most: w = 4 costs 4, driving the other 6 costs 12
    ("minimize fuel", 0, ("13", "4")),
    ("makespan", 5, ("10", "0")),
])
@pytest.mark.parametrize("encoding", ["steps", "auto"])
def test_an_objective_over_the_fluents_the_arguments_change(objective, value, args, encoding):
    from tests.cases import BY_ID
    model, goal = load_program(BY_ID["numargs_fuel"].program, objective)
    result = compile_model(model, objective=goal, encoding=encoding)
    assert result.status == "optimal" and result.objective == value, result.message
    assert result.check.valid and check_schedule(model, result.schedule).valid
    if objective != "minimize fuel":  # (fuel 0 has other optima: drive(15), walk(0))
        assert tuple(a.args[0] for a in result.schedule.actions) == args
    best = interpret(model, all=True, objective=goal).best()
    assert best is not None and best[1].bound == value


def test_an_unbounded_objective_over_an_argument_is_unbounded():
    text = """fluent fuel: number { initially 0; = fuel + d after fill(d, t); }
action fill(d: number, t) poss d >= 1;
maximize fuel;
"""
    bounded = compile_model(load_model_text(text + "main { pi d [ ?(d <= 40); fill(d, 1) ] | fill(30, 1) }\n"))
    assert bounded.status == "optimal" and bounded.objective == 40
    unbounded = compile_model(load_model_text(text + "main { pi d [ ?(d <= 40); fill(d, 1) ] | "
                                                     "{ fill(30, 1); pi d [ fill(d, 2) ] } }\n"))
    assert unbounded.status == "unbounded", unbounded.message
    assert unbounded.schedule.actions[0].args == ("30",) and unbounded.check.valid


def test_the_milp_continuation_gives_way_to_the_search_for_arguments_over_unknowns():
    from tests.cases import NUMERIC_ARGS
    model = load_model(NUMERIC_ARGS.program)
    late = [TimedAction("drive", ("mine", "4"), Fraction(2))]
    assert continue_model(model, late, ("makespan", None)).status == "unsupported"
    plan = interpret(model).executions[0].schedule
    mon = Monitor(model, plan)
    update = mon.observe("drive", ("mine", "4"), Fraction(2))
    assert update.status in ("retimed", "replanned"), update.message
    assert [(a.name, a.args, a.time) for a in mon.rest] == [("refuel", ("3",), 5), ("drive", ("depot", "4"), 6)]


def test_the_compiler_refuses_an_exogenous_action_with_a_numeric_argument():
    text = TANK + "exogenous action leak(q: number, t);\naction wait(t);\nmain { wait(0) }\n"
    with pytest.raises(CompileError) as e:
        ground(load_model_text(text))
    assert "numeric arguments of exogenous actions (`q` of `leak`)" in e.value.message


@pytest.mark.parametrize("objective, value, args", [("minimize fuel", 6, ["1", "2"]), ("maximize fuel", 7, ["3"])])
def test_computed_arguments_compile_to_the_interpreters_best(objective, value, args, tmp_path):
    # burn(3) (fuel 7), or burn(1), burn(1), burn(2 * 1) (fuel 6): the arguments are numbers when grounded
    text = TANK + "proc twice(x) burn(x, now); burn(2 * x, now + 1) endproc\n" \
                  "main { burn(3, 1) | { burn(1, 0); ?(fuel = 9); twice(1) } }\n"
    path = tmp_path / "burns.gol"
    path.write_text(text)
    run = run_cli("compile", path, "--objective", objective, "--json")
    assert run.status == 0, run.err
    doc = json.loads(run.out)
    assert doc["status"] == "optimal" and doc["objective"]["value"] == str(value)
    assert [a for x in doc["actions"] for a in x["args"]][-len(args):] == args
    model, goal = load_program(path, objective)
    best = interpret(model, all=True, objective=goal).best()
    assert best is not None and best[1].bound == value


def test_the_monitor_takes_numeric_arguments_of_observed_actions():
    from tests.cases import NUMERIC_ARGS_COMPUTED

    model = load_program(NUMERIC_ARGS_COMPUTED.program, "maximize fuel")[0]
    plan = interpret(model, all=True).executions[1].schedule  # by the port: drive(port, 3), refuel(4), drive(mine, 2)
    mon = Monitor(model, plan)
    late = mon.observe("drive", ("port", "3"), Fraction(4))
    assert late.status != "rejected" and [(a.args, a.time) for a in mon.rest] == [(("4",), 5), (("mine", "2"), 7)]
    bad = mon.observe("refuel", ("x",), Fraction(5))
    assert bad.status == "rejected" and "`x` is not a number" in bad.message
    wrong = mon.observe("refuel", ("3",), Fraction(5))
    assert wrong.status == "rejected" and "cannot perform refuel(3) here" in wrong.message


HOT = """fluent fuel: number { initially 10; = fuel - 2 * d after go(d, t) when d > 3; }
fluent hot { true after go(d, t) when d > 3; }
action go(d: number, t);
action done(t) poss hot;
"""


@pytest.mark.parametrize("encoding", ["steps", "auto"])
def test_an_effect_condition_over_an_argument_over_unknowns_is_a_case_split(encoding):
    # before: the condition, undecided by the tables, was taken as false, and `done` never possible: "infeasible"
    model = load_model_text(HOT + "main { pi d [ ?(d >= 0 and d <= 5); go(d, 1) ]; done(2) }\n")
    result = compile_model(model, encoding=encoding)
    assert result.status == "optimal" and result.objective == 2, result.message
    (go, _) = result.schedule.actions
    assert Fraction(go.args[0]) > 3 and result.check.valid
    best = compile_file_text(HOT + "maximize fuel;\nmain { pi d [ ?(d >= 0 and d <= 5); go(d, 1) ]; done(2) }\n")
    assert best.status == "feasible" and "not attained" in best.message  # sup 10 - 2 * 3 = 4: hot needs d > 3
    assert 0 <= best.objective < 4
    assert best.check.valid


def compile_file_text(text: str):
    return compile_model(load_model_text(text))


def test_an_object_fluent_effect_condition_over_an_argument_over_unknowns_is_refused_at_its_place(tmp_path):
    text = "sort P = {a, b};\nfluent at: P { initially a; = b after go(d, t) when d > 3; }\naction go(d: number, t);\n" \
           "action done(t) poss at = b;\nmain { pi d [ ?(d >= 0 and d <= 5); go(d, 1) ]; done(2) }\n"
    path = tmp_path / "at.gol"
    path.write_text(text)
    run = run_cli("compile", path)
    assert run.status == 2 and "Traceback" not in run.err
    assert "at.gol:2:29: unsupported: the compiler does not yet encode effect conditions over numeric arguments" in run.err
    assert run_cli("interpret", path).status == 0
