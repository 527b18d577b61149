"""Solve a MilpModel with cvxpy (HiGHS embedded by default, SCIP selectable) and map the solver's
answer to an honest status.

Known traps handled here: HiGHS reports `optimal` when it stops at its relative gap (we pass the
gap the user asked for, 0 by default, and report `feasible` with the gap when it is not closed);
at a time limit HiGHS returns a meaningless vector when it has no incumbent (we look at the primal
solution status); SCIP raises an error at a time limit with no incumbent; HiGHS prints a banner on
stdout the first time it starts (fd 1 is silenced while solving); HiGHS's thread pool is global to
the process and fixed by the first solve that starts it (the time-bound LPs of
compiler/passes/timebounds.py run before the MILP), so a later solve asking for another thread
count fails: the pool is restarted with the MILP's own count before it is solved.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from tgolc.compiler.errors import OutputError, SolverError, UsageError
from tgolc.compiler.quiet import quiet_stdout

SOLVERS = {"HIGHS": "highspy", "SCIP": "pyscipopt"}  # name -> module that provides it


def available(name: str) -> bool:
    import importlib.util
    return importlib.util.find_spec(SOLVERS[name]) is not None


@dataclass
class SolveResult:
    status: str  # optimal | feasible | infeasible | unknown
    values: np.ndarray | None
    objective: float | None
    bound: float | None
    gap: float | None
    seconds: float
    solver: str
    excluded: int = 0  # answers the exact semantics rejected, excluded by cuts (see solve)


def write_model(m, path: str) -> None:
    """Write the MILP as an LP or MPS file (by the file's ending) with the encoder's names: which
    step, control state, edge and action every column stands for. Written atomically
    (compiler/output.py); the caller has refused an existing file without --force."""
    import highspy
    import scipy.sparse as sp
    from tgolc.compiler.output import atomic_path

    A = sp.vstack([m.A_ub, m.A_eq]).tocsc()
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
    lp.col_cost_ = m.c if m.sense == "min" else -m.c
    lp.col_lower_, lp.col_upper_ = m.lower, m.upper
    lp.row_lower_ = np.concatenate([np.full(m.A_ub.shape[0], -np.inf), m.b_eq])
    lp.row_upper_ = np.concatenate([m.b_ub, m.b_eq])
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
    lp.integrality_ = [highspy.HighsVarType.kInteger if i else highspy.HighsVarType.kContinuous for i in m.integer]
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    with quiet_stdout():
        h.passModel(lp)
        for i, name in enumerate(m.names):
            h.passColName(i, _lp_name(name, i))
        for i in range(A.shape[0]):
            h.passRowName(i, f"r{i}")
        with atomic_path(path, force=True) as tmp:
            if h.writeModel(str(tmp)) != highspy.HighsStatus.kOk:
                raise OutputError(f"cannot write the model to {path}: HiGHS could not write it")


def _lp_name(name: str, index: int) -> str:
    """LP-file-safe names (letters, digits, underscores), unique by their column index:
    x[3,giveCoffee(sue)@n4->n17] becomes x_3_giveCoffee_sue__n4_n17__c12."""
    safe = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name)
    return f"{safe}_c{index}"


@dataclass(frozen=True)
class Tolerances:
    """What the solver may get wrong: a row or bound by `feasibility`, an integer column by
    `integrality` (a binary at 1 - 1e-6 lets a big-M row of coefficient 100 slip by 1e-4, the margin
    of a strict inequality)."""

    feasibility: float
    integrality: float


DEFAULT_TOLERANCES = Tolerances(1e-6, 1e-6)  # HiGHS's and SCIP's own defaults, stated
TIGHT_TOLERANCES = Tolerances(1e-9, 1e-9)  # after an answer the exact semantics rejected
MAX_REJECTED = 8  # answers rejected by `executable` before giving up (status unknown)


def solve(m, solver: str = "HIGHS", time_limit: float | None = None, gap: float = 0.0,
          threads: int | None = None, emit: str | None = None, executable=None) -> SolveResult:
    """Solve m. `executable(actions)`, if given, checks the action sequence an answer decodes to with
    the exact semantics; an answer it rejects (a solver tolerance bent a row) is excluded by a no-good
    cut on the selectors that decode to it (`m.selectors()`), and the model is solved again with
    tighter tolerances. The excluded assignments are not executions, so an optimum over the remaining
    ones is the optimum; `excluded` says how many were cut, and after MAX_REJECTED the status is
    `unknown`. `time_limit`: seconds from this call (the rest of the command's deadline; above 0);
    building and canonicalising the problem count, the solver gets what is left."""
    called = time.monotonic()
    if not (math.isfinite(gap) and 0 <= gap < 1):
        raise UsageError(f"a relative gap of {gap}: it must be a finite number from 0 up to, not including, 1")
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise UsageError(f"a time limit of {time_limit} s: it must be a finite number of seconds above 0")
    if emit:
        write_model(m, emit)
    solver = solver.upper()
    if solver not in SOLVERS:
        raise SolverError(f"unknown solver {solver}; choose one of {', '.join(SOLVERS)}")
    if not available(solver):
        raise SolverError(f"the {solver} solver is not installed", hint=f"pip install {SOLVERS[solver]}")
    deadline = called + time_limit if time_limit else None
    cuts: list[tuple[list[int], list[int]]] = []
    tolerances, spent = DEFAULT_TOLERANCES, 0.0
    while True:
        left = max(0.1, deadline - time.monotonic()) if deadline else None
        result = _solve_once(m, solver, left, gap, threads, tolerances, cuts)
        spent += result.seconds
        result.seconds, result.excluded = spent, len(cuts)
        if result.values is None or executable is None or executable(m.decode(result.values)):
            return result
        if len(cuts) == MAX_REJECTED or (deadline and time.monotonic() > deadline):
            return SolveResult("unknown", None, None, None, None, spent, solver, len(cuts) + 1)
        cuts.append(_no_good(m.selectors(), result.values))
        tolerances = TIGHT_TOLERANCES


def _no_good(selectors: list[int], values: np.ndarray) -> tuple[list[int], list[int]]:
    """The selectors at 1 and at 0 in values: the cut sum(ones) - sum(zeros) <= len(ones) - 1 excludes
    exactly that assignment of them."""
    ones = [c for c in selectors if values[c] > 0.5]
    return ones, [c for c in selectors if values[c] <= 0.5]


def _cut_rows(cuts, n: int):
    import scipy.sparse as sp

    rows, cols, data = [], [], []
    for i, (ones, zeros) in enumerate(cuts):
        rows += [i] * (len(ones) + len(zeros))
        cols += ones + zeros
        data += [1.0] * len(ones) + [-1.0] * len(zeros)
    return sp.csr_matrix((data, (rows, cols)), shape=(len(cuts), n)), np.array([len(o) - 1.0 for o, _ in cuts])


def _solve_once(m, solver: str, time_limit: float | None, gap: float, threads: int | None, tol: Tolerances,
                cuts: list) -> SolveResult:
    import cvxpy as cp

    n = len(m.names)
    ints = np.flatnonzero(m.integer)
    conts = np.flatnonzero(~m.integer)
    xb = cp.Variable(len(ints), boolean=True) if len(ints) else None
    xc = cp.Variable(len(conts)) if len(conts) else None

    def full(A):
        parts = []
        if xb is not None:
            parts.append(A[:, ints] @ xb)
        if xc is not None:
            parts.append(A[:, conts] @ xc)
        return sum(parts[1:], parts[0])

    cons = []
    if m.A_ub.shape[0]:
        cons.append(full(m.A_ub) <= m.b_ub)
    if m.A_eq.shape[0]:
        cons.append(full(m.A_eq) == m.b_eq)
    if cuts:
        A_cut, b_cut = _cut_rows(cuts, n)
        cons.append(full(A_cut) <= b_cut)
    if xc is not None:
        lo, hi = m.lower[conts], m.upper[conts]
        cons += [xc >= lo, xc <= hi]
    expr = 0
    if xb is not None and np.any(m.c[ints]):
        expr = expr + m.c[ints] @ xb
    if xc is not None and np.any(m.c[conts]):
        expr = expr + m.c[conts] @ xc
    objective = cp.Minimize(expr) if m.sense == "min" else cp.Maximize(expr)
    prob = cp.Problem(objective, cons)
    called = time.monotonic()
    if time_limit is not None:
        prob.get_problem_data(getattr(cp, solver))  # canonicalised now (cvxpy keeps it), not on the solver's clock
        time_limit -= time.monotonic() - called
        if time_limit <= 0:
            return SolveResult("unknown", None, None, None, None, time.monotonic() - called, solver)
    opts = _options(solver, time_limit, gap, threads, tol)
    if solver == "HIGHS":
        _restart_highs_pool()
    start = time.monotonic()
    import warnings

    try:
        with quiet_stdout(), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "solution may be inaccurate": every schedule is re-timed exactly and checked
            prob.solve(solver=getattr(cp, solver), **opts)
    except cp.error.SolverError as e:
        if time_limit and solver == "SCIP":
            return SolveResult("unknown", None, None, None, None, time.monotonic() - start, solver)
        raise SolverError(f"{solver} failed: {e}") from None
    seconds = time.monotonic() - start
    return _result(prob, m, xb, xc, ints, conts, n, solver, seconds, gap)


def _options(solver: str, time_limit: float | None, gap: float, threads: int | None, tol: Tolerances) -> dict:
    if solver == "HIGHS":
        opts: dict = {"mip_rel_gap": gap, "mip_abs_gap": 1e-9 if gap == 0 else 1e-6,
                      "mip_feasibility_tolerance": tol.integrality,
                      "primal_feasibility_tolerance": min(tol.feasibility, 1e-7)}  # HiGHS's LP default is 1e-7
        if time_limit:
            opts["time_limit"] = float(time_limit)
        if threads:
            opts["threads"] = int(threads)
        return opts
    params: dict = {"limits/gap": gap, "numerics/feastol": min(tol.feasibility, tol.integrality)}  # SCIP: one for both
    if time_limit:
        params["limits/time"] = float(time_limit)
    if threads:
        params["parallel/maxnthreads"] = int(threads)
    return {"scip_params": params}


def _restart_highs_pool() -> None:
    """Stop HiGHS's global thread pool, so that the next solve starts it with its own `threads`
    option (the user's, or HiGHS's default). Solves that leave `threads` at its default accept a
    pool of any size (the time-bound LPs do), solves that set it need a pool of that size."""
    import highspy

    highspy.Highs.resetGlobalScheduler(True)


def _result(prob, m, xb, xc, ints, conts, n, solver, seconds, gap) -> SolveResult:
    import cvxpy as cp

    status = prob.status
    stats = prob.solver_stats.extra_stats if prob.solver_stats is not None else None
    if status in (cp.INFEASIBLE, getattr(cp, "INFEASIBLE_OR_UNBOUNDED", "infeasible_or_unbounded")):
        return SolveResult("infeasible", None, None, None, None, seconds, solver)
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE, cp.USER_LIMIT):
        if status == cp.USER_LIMIT or xb is None or xb.value is None:
            return SolveResult("unknown", None, None, None, None, seconds, solver)
        raise SolverError(f"{solver} returned status {status}")
    has_incumbent = (xb is None or xb.value is not None) and (xc is None or xc.value is not None)
    bound = mip_gap = None
    if solver == "HIGHS" and stats is not None:
        has_incumbent = has_incumbent and getattr(stats, "primal_solution_status", 2) == 2
        bound = getattr(stats, "mip_dual_bound", None)
        mip_gap = getattr(stats, "mip_gap", None)
    if not has_incumbent:
        return SolveResult("unknown", None, None, bound, None, seconds, solver)
    values = np.zeros(n)
    if xb is not None:
        values[ints] = xb.value
    if xc is not None:
        values[conts] = xc.value
    obj = float(prob.value) if prob.value is not None else None
    closed = status == cp.OPTIMAL and (mip_gap is None or mip_gap <= 1e-9 or abs(obj - (bound or obj)) <= 1e-6)
    if solver == "SCIP" and status == cp.OPTIMAL and gap > 0:
        closed = False  # SCIP stops at the requested gap and calls it optimal
        try:
            model = prob.solver_stats.extra_stats
            closed = model.getGap() <= 1e-9
            mip_gap = model.getGap()
        except AttributeError:  # a cvxpy without SCIP's model in its stats: the gap stays unknown, not closed
            pass
    if closed:
        return SolveResult("optimal", values, obj, obj, 0.0, seconds, solver)
    return SolveResult("feasible", values, obj, bound, mip_gap, seconds, solver)
