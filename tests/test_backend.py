"""Solver statuses mapped honestly (compiler/backends/milp/backend.py), and the model file."""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from types import SimpleNamespace

import cvxpy as cp
import numpy as np
import pytest
from tgolc.compiler.api import compile_file, compile_model, load_model
from tgolc.compiler.backends.milp import backend
from tgolc.compiler.deadline import Deadline
from tgolc.compiler.errors import SolverError, UsageError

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


def test_a_gap_within_the_tolerance_highs_keeps_under_its_bound_is_closed():
    """Dumas n40w60.001: HiGHS's bound sat at 534.999999 under the incumbent 535 from the root on (its
    integrality tolerance, 1e-6, below the relaxation); asked for an absolute gap of 1e-9 it searched 29 s
    for an incumbent using that tolerance. The gap asked for and accepted is twice the tolerance."""
    assert backend.highs_options(0.0, None, None)["mip_abs_gap"] == 2 * backend.DEFAULT_TOLERANCES.integrality
    tight = backend.highs_options(0.0, None, None, backend.TIGHT_TOLERANCES)
    assert tight["mip_abs_gap"] == 2 * backend.TIGHT_TOLERANCES.integrality
    assert _highs("kOptimal", objective=535.0, mip_gap=1.87e-9, bound=534.999999).status == "optimal"
    assert _highs("kOptimal", objective=535.0, mip_gap=5.6e-9, bound=534.999997).status == "feasible"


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


def test_with_z3_the_emitted_model_is_the_exact_one_z3_solves(tmp_path):
    """--emit-model with --solver Z3 writes the exact model as SMT-LIB 2 (rational numbers, its objective
    as z3's `minimize`), not the float MILP: z3 reads it back and proves the same optimum, exactly."""
    import z3

    path = tmp_path / "coffee.smt2"
    r = compile_file(COFFEE, solver="Z3", emit_model=str(path))
    text = path.read_text()
    assert "; c0: tau[0]" in text and "(minimize " in text and "giveCoffee(sue)" in text
    opt = z3.Optimize()
    opt.from_string(text)
    assert r.status == "optimal" and opt.check() == z3.sat
    best = opt.model().eval(opt.objectives()[0])
    assert Fraction(best.numerator_as_long(), best.denominator_as_long()) == r.objective == 155


# ---------------------------------------------------------------------------------------------
# --time-limit bounds every phase (compiler/deadline.py): one Deadline goes through grounding, the
# time-bound LPs, encoding, the solve, re-timing and checking; each stops with an honest status


@dataclass(frozen=True)
class _Recording(Deadline):
    """Never runs out; remembers the phases that asked."""

    seen: list = field(default_factory=list)

    def check(self, phase: str) -> None:
        self.seen.append(phase)


@dataclass(frozen=True)
class _RunsOutIn(Deadline):
    """Runs out when the given phase first asks (a deterministic stand-in for a slow phase)."""

    phase: str = ""

    def check(self, phase: str) -> None:
        if phase == self.phase:
            raise self.reached(phase)


def test_every_phase_asks_the_deadline():
    seen = _Recording(seconds=100.0)
    r = compile_model(load_model(COFFEE), path=COFFEE, deadline=seen)
    assert r.status == "optimal"
    assert {"grounding", "bounding times", "encoding"} <= set(seen.seen)


@pytest.mark.parametrize("phase", ["grounding", "bounding times", "encoding"])
def test_a_deadline_that_runs_out_in_a_phase_says_which(phase):
    r = compile_model(load_model(COFFEE), path=COFFEE, deadline=_RunsOutIn(seconds=2.0, phase=phase))
    assert r.status == "unknown" and r.schedule is None
    assert r.message == f"unknown: the time limit of 2 s ran out while {phase}"


def test_out_of_time_while_re_timing_shows_no_schedule(monkeypatch):
    import tgolc.runtime.retime as retime
    from tgolc.runtime.search import TimeUp

    def slow(*args, **kwargs):
        raise TimeUp()
    monkeypatch.setattr(retime, "retime", slow)
    r = compile_model(load_model(COFFEE), path=COFFEE, time_limit=50)
    assert r.status == "unknown" and r.schedule is None
    assert "ran out while timing exactly the schedule the solver found" in r.message


def test_the_solver_leaves_time_for_re_timing_and_checking_its_answer(monkeypatch):
    """n60w40.003 at --time-limit 60: HiGHS was given all that was left, stopped at the deadline with a
    schedule, and the re-timing had no time left: `unknown` for a found schedule. The solver's limit now
    keeps a reserve (pipeline.solver_seconds) so that a time-limited answer is re-timed: `feasible`."""
    import time

    from tgolc.compiler import pipeline

    given = []
    solve = backend.solve

    def recording(m, solver, time_limit, *args, **kwargs):
        given.append(time_limit)
        return solve(m, solver, time_limit, *args, **kwargs)
    monkeypatch.setattr(backend, "solve", recording)
    r = compile_model(load_model(COFFEE), path=COFFEE, time_limit=50)
    assert r.status == "optimal" and given and all(0 < t <= 50 - 50 * pipeline.AFTER_SOLVE_SHARE for t in given)
    nearly = Deadline(50.0, time.monotonic() + 0.5)  # less left than the reserve: the solver gets half of it
    assert 0 < pipeline.solver_seconds(nearly, "encoding") <= 0.25
    assert pipeline.solver_seconds(Deadline.after(None), "encoding") is None
    late = Deadline(25.0, time.monotonic() + 10.0)  # 15 s spent before the solve: 3 s kept for re-timing
    assert 6.5 < pipeline.solver_seconds(late, "encoding") <= 10.0 - 15 * pipeline.AFTER_SOLVE_PER_SPENT


def test_out_of_time_while_checking_keeps_the_schedule_marked_unchecked(monkeypatch):
    import tgolc.runtime.checker as checker
    from tgolc.runtime.search import TimeUp

    from tests.support import run_cli

    def slow(*args, **kwargs):
        raise TimeUp()
    monkeypatch.setattr(checker, "check_schedule", slow)
    r = compile_model(load_model(COFFEE), path=COFFEE, time_limit=50)
    assert r.status == "optimal" and r.schedule is not None and r.check is None
    assert "unchecked: the time limit of 50 s ran out while checking it" in r.message
    run = run_cli("compile", COFFEE, "--time-limit", "50")
    assert run.status == 0 and "checked: valid" not in run.out and "; unchecked" in run.out, run


def test_re_timing_and_checking_stop_at_the_deadline():
    """explore (runtime/search.py) looks at the clock every 256 configurations: a long trace gets there."""
    import time
    from fractions import Fraction

    from tgolc.compiler.api import load_model_text
    from tgolc.runtime.checker import check_schedule
    from tgolc.runtime.retime import retime
    from tgolc.runtime.search import TimeUp
    from tgolc.runtime.trace import Schedule, TimedAction

    model = load_model_text("action a(t);\nmain { { pi x { ?(x >= now); a(x) } }* }\n")
    schedule = Schedule([TimedAction("a", (), Fraction(i)) for i in range(600)], "<string>", "")
    assert check_schedule(model, schedule, deadline=time.monotonic() + 600).valid
    past = time.monotonic() - 1
    with pytest.raises(TimeUp):
        check_schedule(model, schedule, deadline=past)
    with pytest.raises(TimeUp):
        retime(model, [("a", ())] * 600, ("makespan", None), "<string>", deadline=past)


def test_solver_options_are_checked_at_the_api_too():
    from tgolc.compiler.api import compile_file as cf

    for gap in (-1.0, float("nan"), 1.0):
        with pytest.raises(UsageError):
            cf(COFFEE, gap=gap)
    for limit in (0, -1.0, float("nan"), float("inf")):
        with pytest.raises(UsageError):
            Deadline.after(limit)
# ---------------------------------------------------------------------------------------------- threads
# HiGHS's thread pool is global to the process: the time-bound LPs (compiler/passes/timebounds.py) start it
# before the MILP, and a MILP asking for another thread count failed ("HIGHS failed").
def test_thread_counts_in_one_process():
    for threads in (1, 2, None, 1):
        r = compile_file(COFFEE, threads=threads)
        assert (r.status, r.objective) == ("optimal", 155), threads


@pytest.mark.parametrize("threads", ["1", "2"])
def test_thread_counts_in_separate_processes(threads):
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "tgolc", "compile", str(COFFEE), "--threads", threads],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "optimal: makespan = 155" in done.stdout


# ---------------------------------------------------------------------------------------------- answers the exact check rejects
def _choice_model():
    from tgolc.compiler.api import load_model_text
    from tgolc.compiler.backends.milp.encode import encode
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.ground import ground

    model = load_model_text("action a(t);\naction b(t);\naction c(t);\nmain { a(1) | b(2) | c(3) }\n", "abc.gol")
    return encode(compress(ground(model)), 1, ("makespan", None))


def _names(actions) -> str:
    return "".join(a.name for a in actions)


@pytest.mark.parametrize("solver", ["HIGHS", "SCIP"])
def test_a_rejected_answer_is_cut_off_and_the_next_best_one_found(solver):
    if not backend.available(solver):
        pytest.skip(f"{solver} is not installed")
    m = _choice_model()
    seen: list[str] = []

    def executable(actions) -> bool:
        seen.append(_names(actions))
        return _names(actions) != "a"

    r = backend.solve(m, solver, executable=executable)
    assert (r.status, r.objective, r.excluded, _names(m.decode(r.values))) == ("optimal", 2.0, 1, "b")
    assert seen == ["a", "b"]


@pytest.mark.parametrize("solver", ["HIGHS", "SCIP"])
def test_when_every_answer_is_rejected_there_is_no_execution(solver):
    if not backend.available(solver):
        pytest.skip(f"{solver} is not installed")
    r = backend.solve(_choice_model(), solver, executable=lambda actions: False)
    assert (r.status, r.excluded, r.values) == ("infeasible", 3, None)


def test_after_too_many_rejected_answers_the_status_is_unknown(monkeypatch):
    monkeypatch.setattr(backend, "MAX_REJECTED", 1)
    r = backend.solve(_choice_model(), executable=lambda actions: False)
    assert (r.status, r.excluded, r.values) == ("unknown", 2, None)


def test_the_tolerances_reach_the_solvers():
    tight = backend.TIGHT_TOLERANCES
    highs = backend.highs_options(0.0, None, None, tight)
    assert highs["mip_feasibility_tolerance"] == tight.integrality
    assert highs["primal_feasibility_tolerance"] == tight.feasibility
    scip = backend.CVXPY_SOLVERS["SCIP"].options(0.0, None, None, tight)
    assert scip["scip_params"]["numerics/feastol"] == tight.feasibility
    for name, solver in backend.CVXPY_SOLVERS.items():  # every solver's options name both tolerances
        opts = solver.options(0.0, None, None, tight)
        flat = {**opts, **next((v for v in opts.values() if isinstance(v, dict)), {})}
        assert sum(v == tight.feasibility for v in flat.values()) >= 1, name


def test_the_time_left_for_a_solver_is_read_once_and_never_zero():
    """Deadline.rest: a check and a second look at the clock could hand the solver 0 s (a usage error
    from backend.solve); rest raises the time limit instead."""
    import time

    from tgolc.compiler.errors import TimeLimitReached

    assert Deadline.after(None).rest("encoding") is None
    assert 0 < Deadline.after(100.0).rest("encoding") <= 100.0
    passed = Deadline(5.0, time.monotonic() - 1.0)
    with pytest.raises(TimeLimitReached) as e:
        passed.rest("encoding")
    assert e.value.message == "the time limit of 5 s ran out while encoding"


# ---------------------------------------------------------------------------------------------- rows as HiGHS takes them
def test_rows_are_the_matrices_scipy_builds():
    """backends/milp/rows.py against scipy.sparse: building from dictionaries (entries sorted within each
    row), stacking, scaling, widening and one more entry per row give the same matrices."""
    import numpy as np
    import scipy.sparse as sp
    from tgolc.compiler.backends.milp.rows import Rows

    dicts = [{3: 1.5, 0: -2.0}, {}, {4: 1.0, 1: 2.0, 2: -1.0}]
    a = Rows.of_dicts(dicts, 5)
    ref = sp.csr_matrix(([v for r in dicts for v in r.values()],
                         ([i for i, r in enumerate(dicts) for _ in r], [c for r in dicts for c in r])), shape=(3, 5))
    assert (a.scipy() != ref).nnz == 0 and a.nnz == 5
    assert all(list(a.indices[a.indptr[i]:a.indptr[i + 1]]) == sorted(dicts[i]) for i in range(3))
    b = Rows.of_dicts([{1: 4.0}], 5)
    stacked = Rows.stack([a.scaled(-1.0), b, Rows.empty(5)], 5)
    assert (stacked.scipy() != sp.vstack([-ref, b.scipy()]).tocsr()).nnz == 0 and stacked.shape == (4, 5)
    extra = a.with_entry_per_row(np.array([5, 6, 5]), -1.0, 7)
    want = sp.hstack([ref, sp.csr_matrix(([-1.0] * 3, ([0, 1, 2], [0, 1, 0])), shape=(3, 2))]).tocsr()
    assert (extra.scipy() != want).nnz == 0 and extra.shape == (3, 7)
    assert a.widened(9).scipy().shape == (3, 9)
    assert (Rows.of(ref).scipy() != ref).nnz == 0 and Rows.of(a) is a
