"""The compiler against the reference interpreter: on every example and corpus program, the compiled
optimum equals the best makespan over all executions the interpreter enumerates, and every compiled
schedule passes the trace checker."""
from __future__ import annotations

from pathlib import Path

import pytest
from tgolc.compiler.api import compile_file, load_model
from tgolc.runtime.checker import check_schedule
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.retime import retime
from tgolc.runtime.semantics import Limits

ROOT = Path(__file__).resolve().parent.parent
PROGRAMS = sorted([ROOT / "examples" / "coffee.gol", ROOT / "examples" / "singing.gol",
                   *(ROOT / "tests" / "cases" / "programs").glob("*.gol")])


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
    model = load_model(path)
    best = min(retime(model, [(a.name, tuple(map(str, a.args))) for a in e.actions], ("makespan", None),
                      str(path)).objective for e in truth.executions)
    assert result.status == "optimal", result.message
    assert result.objective == best
    assert result.check is not None and result.check.valid
    assert check_schedule(load_model(path), result.schedule).valid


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
