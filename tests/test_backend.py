"""Solver statuses mapped honestly (compiler/backends/milp/backend.py), and the model file."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import cvxpy as cp
import numpy as np
import pytest
from tgolc.compiler.api import compile_file
from tgolc.compiler.backends.milp import backend
from tgolc.compiler.errors import SolverError

ROOT = Path(__file__).resolve().parent.parent
COFFEE = ROOT / "examples" / "coffee.gol"


def _highs(status, values=(1.0, 2.0), objective=10.0, bound=10.0, mip_gap=0.0, gap=0.0, is_mip=True, bounded=True):
    vals = None if values is None else np.array(values)
    return backend.highs_answer(status, vals, objective, bound, mip_gap, gap, is_mip, bounded, 0.1)


def test_time_limit_with_an_incumbent_is_feasible_with_its_gap():
    r = _highs("kTimeLimit", objective=12.0, mip_gap=0.25, bound=9.0)
    assert (r.status, r.objective, r.gap, r.bound) == ("feasible", 12.0, 0.25, 9.0)
    assert r.values is not None


def test_time_limit_without_an_incumbent_is_unknown_and_its_vector_is_not_used():
    r = _highs("kTimeLimit", values=None, objective=None, mip_gap=float("inf"), bound=-np.inf)
    assert r.status == "unknown" and r.values is None


def test_optimal_at_the_requested_gap_is_only_feasible():
    r = _highs("kOptimal", objective=12.0, mip_gap=0.05, bound=11.4, gap=0.1)
    assert r.status == "feasible" and r.gap == 0.05


def test_optimal_with_the_gap_closed_is_optimal():
    assert _highs("kOptimal", objective=12.0, mip_gap=0.0, bound=12.0).status == "optimal"


def test_an_lp_optimum_is_optimal_whatever_its_mip_gap_says():
    assert _highs("kOptimal", mip_gap=float("inf"), bound=0.0, is_mip=False).status == "optimal"


def test_infeasible_is_infeasible():
    assert _highs("kInfeasible", values=None, objective=None).status == "infeasible"


def test_infeasible_or_unbounded_is_infeasible_only_when_every_column_is_bounded():
    assert _highs("kUnboundedOrInfeasible", values=None, objective=None).status == "infeasible"
    with pytest.raises(SolverError):
        _highs("kUnboundedOrInfeasible", values=None, objective=None, bounded=False)


def test_unbounded_and_solver_errors_are_errors_not_answers():
    for status in ("kUnbounded", "kSolveError", "kModelError"):
        with pytest.raises(SolverError):
            _highs(status)


def _prob(status, value=10.0, gap=0.0):
    info = SimpleNamespace(getGap=lambda: gap)  # SCIP's model, as cvxpy's extra_stats
    return SimpleNamespace(status=status, value=value, solver_stats=SimpleNamespace(extra_stats=info))


def _cvxpy_map(prob, gap=0.0):
    xb = SimpleNamespace(value=np.array([1.0]))
    xc = SimpleNamespace(value=np.array([2.0]))
    return backend._result(prob, None, xb, xc, np.array([0]), np.array([1]), 2, "SCIP", 0.1, gap)


def test_cvxpy_statuses_map_the_same_way():
    assert _cvxpy_map(_prob(cp.OPTIMAL)).status == "optimal"
    assert _cvxpy_map(_prob(cp.INFEASIBLE, value=None)).status == "infeasible"
    stopped = _cvxpy_map(_prob(cp.OPTIMAL, value=12.0, gap=0.05), gap=0.1)
    assert (stopped.status, stopped.gap) == ("feasible", 0.05)
    assert _cvxpy_map(_prob(cp.OPTIMAL, gap=0.0), gap=0.1).status == "optimal"
    assert _cvxpy_map(_prob(cp.USER_LIMIT, value=12.0, gap=0.2)).status == "feasible"


@pytest.mark.parametrize("solver", ["HIGHS", "SCIP"])
def test_both_paths_agree_on_a_gap_and_an_infeasible_program(solver):
    assert compile_file(COFFEE, solver=solver).objective == 155
    loose = compile_file(COFFEE, solver=solver, gap=0.5)
    assert loose.status in ("optimal", "feasible") and loose.check.valid
    assert compile_file(ROOT / "tests" / "cases" / "programs" / "no_execution.gol", solver=solver).status == "infeasible"


def test_an_unknown_or_missing_solver_is_refused_with_its_name():
    with pytest.raises(SolverError, match="unknown solver NOPE"):
        compile_file(COFFEE, solver="nope")


def test_a_real_time_limit_never_reports_infeasible_or_a_schedule_without_one():
    r = compile_file(COFFEE, time_limit=1e-6)
    assert r.status in ("optimal", "feasible", "unknown")
    assert (r.schedule is None) == (r.status == "unknown")
    if r.schedule is not None:
        assert r.check.valid


def test_the_emitted_model_has_readable_names_and_the_same_optimum(tmp_path):
    import highspy

    path = tmp_path / "coffee.lp"
    compile_file(COFFEE, emit_model=str(path))
    text = path.read_text()
    assert "giveCoffee_sue" in text and "tau_" in text
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.readModel(str(path))
    h.run()
    assert h.getInfo().objective_function_value == pytest.approx(155)
