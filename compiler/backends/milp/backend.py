"""Solve a MilpModel and map the solver's answer to an honest status.

HiGHS, the default, is called directly (highspy takes the encoder's sparse rows as they are: no
cvxpy import, no canonicalisation); so is Z3, the exact backend (compiler/backends/z3: the model's
exact form, rational numbers and strict rows, solved by z3's optimiser). Every other MILP solver goes through cvxpy, which is imported
only when one of them is chosen: SCIP, and a user's GUROBI, CPLEX, MOSEK or COPT (`CVXPY_SOLVERS`:
the module each needs, checked without importing it, and how the gap, time limit and threads are
passed to it).

Known traps handled here: HiGHS reports `optimal` when it stops at its relative gap (we pass the
gap the user asked for, 0 by default, and report `feasible` with the gap when it is not closed);
at a time limit HiGHS returns a meaningless vector when it has no incumbent (we look at the primal
solution status); SCIP raises an error at a time limit with no incumbent; HiGHS prints a banner on
stdout the first time it starts (fd 1 is silenced while solving); HiGHS's thread pool is global
and keeps the thread count of the first solve (it is restarted before each MILP solve, so that
`--threads` is kept).

Tolerances: the first solve uses the solvers' default feasibility and integrality tolerances
(1e-6), stated in `DEFAULT_TOLERANCES`. An answer whose action sequence the exact semantics cannot
execute (`executable`, given by the pipeline) is excluded by a no-good cut on its selectors and the
model is solved again with `TIGHT_TOLERANCES`, at most MAX_REJECTED times.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from tgolc.compiler.errors import OutputError, SolverError, UsageError
from tgolc.compiler.quiet import quiet_stdout

if TYPE_CHECKING:
    import numpy as np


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


@dataclass(frozen=True)
class CvxpySolver:
    """A MILP solver reached through cvxpy: the module that provides it (its availability is checked
    without importing it) and the names of its options. `params`: the cvxpy keyword that takes them
    as one dict (SCIP, CPLEX, MOSEK), or None when they are keywords themselves (GUROBI, COPT)."""

    module: str
    params: str | None
    gap: str
    time_limit: str
    threads: str
    feasibility: str
    integrality: str  # the same name as `feasibility` where the solver has one tolerance for both

    def options(self, gap: float, time_limit: float | None, threads: int | None, tol: Tolerances) -> dict:
        """cvxpy's solve options for this solver."""
        opts: dict = {self.gap: gap, self.feasibility: tol.feasibility}
        opts[self.integrality] = min(opts.get(self.integrality, tol.integrality), tol.integrality)
        if time_limit:
            opts[self.time_limit] = float(time_limit)
        if threads:
            opts[self.threads] = int(threads)
        return {self.params: opts} if self.params else opts


CVXPY_SOLVERS = {
    "SCIP": CvxpySolver("pyscipopt", "scip_params", "limits/gap", "limits/time", "parallel/maxnthreads",
                        "numerics/feastol", "numerics/feastol"),
    "GUROBI": CvxpySolver("gurobipy", None, "MIPGap", "TimeLimit", "Threads", "FeasibilityTol", "IntFeasTol"),
    "CPLEX": CvxpySolver("cplex", "cplex_params", "mip.tolerances.mipgap", "timelimit", "threads",
                         "simplex.tolerances.feasibility", "mip.tolerances.integrality"),
    "MOSEK": CvxpySolver("mosek", "mosek_params", "MSK_DPAR_MIO_TOL_REL_GAP", "MSK_DPAR_MIO_MAX_TIME",
                         "MSK_IPAR_NUM_THREADS", "MSK_DPAR_MIO_TOL_FEAS", "MSK_DPAR_MIO_TOL_ABS_RELAX_INT"),
    "COPT": CvxpySolver("coptpy", None, "RelGap", "TimeLimit", "Threads", "FeasTol", "IntTol"),
}
EXACT_SOLVERS = frozenset({"Z3"})  # solve the model's exact form: models for them are not pruned by float bounds
DIRECT_SOLVERS = {"HIGHS": "highspy", "Z3": "z3"}  # called directly, not through cvxpy: name -> module
SOLVERS = {**DIRECT_SOLVERS, **{name: s.module for name, s in CVXPY_SOLVERS.items()}}  # name -> module


def available(name: str) -> bool:
    import importlib.util
    return importlib.util.find_spec(SOLVERS[name]) is not None and (name in DIRECT_SOLVERS or _has_cvxpy())


def _has_cvxpy() -> bool:
    import importlib.util
    return importlib.util.find_spec("cvxpy") is not None


@dataclass
class SolveResult:
    status: str  # optimal | feasible | infeasible | unknown
    values: np.ndarray | None  # numpy: imported where it is used, so that the CLI starts without it
    objective: float | None
    bound: float | None
    gap: float | None
    seconds: float
    solver: str
    excluded: int = 0  # answers the exact semantics rejected, excluded by cuts (see solve)
    strict: bool = False  # strict inequalities were solved as strict (no margin): the exact backend


def write_model(m, path: str, lp=None):
    """Write the MILP as an LP or MPS file (by the file's ending) with the encoder's names: which
    step, control state, edge and action every column stands for. Written atomically
    (compiler/output.py); the caller has refused an existing file without --force. `lp`: m as
    _highs_lp built it, if the caller has it; returned without names, for the solve."""
    import highspy
    from tgolc.compiler.output import atomic_path

    lp = _highs_lp(m) if lp is None else lp
    lp.col_names_ = [_lp_name(name, i) for i, name in enumerate(m.names)]  # in the model: one call, not one per name
    lp.row_names_ = [f"r{i}" for i in range(lp.num_row_)]
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    with quiet_stdout():
        h.passModel(lp)
        with atomic_path(path, force=True) as tmp:
            if h.writeModel(str(tmp)) != highspy.HighsStatus.kOk:
                raise OutputError(f"cannot write the model to {path}: HiGHS could not write it")
    lp.col_names_, lp.row_names_ = [], []  # Highs copied the model: the solve gets it as _highs_lp built it
    return lp


def _highs_lp(m, cuts: list | None = None):
    """The MILP as a highspy HighsLp, minimised (a maximisation's costs negated): the rows A_ub, the
    no-good cuts (see solve), then A_eq, row-wise, as the encoder built them (rows.py)."""
    import highspy
    import numpy as np
    from tgolc.compiler.backends.milp.rows import Rows

    n = len(m.names)
    A_ub, b_ub = Rows.of(m.A_ub), m.b_ub
    if cuts:
        A_cut, b_cut = _cut_rows(cuts, n)
        A_ub, b_ub = Rows.stack([A_ub, A_cut], n), np.concatenate([b_ub, b_cut])
    A = Rows.stack([A_ub, Rows.of(m.A_eq)], n)
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, A.shape[0]
    lp.col_cost_ = m.c if m.sense == "min" else -m.c
    lp.col_lower_, lp.col_upper_ = m.lower, m.upper
    lp.row_lower_ = np.concatenate([np.full(A_ub.shape[0], -np.inf), m.b_eq])
    lp.row_upper_ = np.concatenate([b_ub, m.b_eq])
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
    integer, continuous = highspy.HighsVarType.kInteger, highspy.HighsVarType.kContinuous
    flags = m.integer.tolist() if isinstance(m.integer, np.ndarray) else m.integer  # Python bools: fast to test
    lp.integrality_ = [integer if i else continuous for i in flags]
    return lp


def _lp_name(name: str, index: int) -> str:
    """LP-file-safe names (letters, digits, underscores), unique by their column index:
    x[3,giveCoffee(sue)@n4->n17] becomes x_3_giveCoffee_sue__n4_n17__c12."""
    safe = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name)
    return f"{safe}_c{index}"


def solve(m, solver: str = "HIGHS", time_limit: float | None = None, gap: float = 0.0,
          threads: int | None = None, emit: str | None = None, executable=None) -> SolveResult:
    """Solve m. `executable(actions)`, if given, checks the action sequence an answer decodes to with
    the exact semantics; an answer it rejects (a solver tolerance bent a row) is excluded by a no-good
    cut on the selectors that decode to it (`m.selectors()`), and the model is solved again with
    tighter tolerances. The excluded assignments are not executions, so an optimum over the remaining
    ones is the optimum; `excluded` says how many were cut, and after MAX_REJECTED the status is
    `unknown`. `time_limit`: seconds from this call (the rest of the command's deadline; above 0);
    building the solver's model counts, the solver gets what is left."""
    called = time.monotonic()
    if not (math.isfinite(gap) and 0 <= gap < 1):
        raise UsageError(f"a relative gap of {gap}: it must be a finite number from 0 up to, not including, 1")
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise UsageError(f"a time limit of {time_limit} s: it must be a finite number of seconds above 0")
    built = None  # the HighsLp of m without cuts, built once for the file and the first solve
    if emit and solver.upper() == "Z3":  # the exact model, the one Z3 solves (SMT-LIB), not the float one
        from tgolc.compiler.backends.z3.optimize import write_smtlib
        write_smtlib(m, emit)
    elif emit:
        built = write_model(m, emit, _highs_lp(m) if solver.upper() == "HIGHS" else None)
    solver = solver.upper()
    if solver not in SOLVERS:
        raise SolverError(f"unknown solver {solver}; choose one of {', '.join(SOLVERS)}")
    if not available(solver):
        needs = SOLVERS[solver] if solver in DIRECT_SOLVERS or _has_cvxpy() else f"cvxpy {SOLVERS[solver]}"
        needs = "z3-solver" if solver == "Z3" else needs  # the package that installs the module z3
        raise SolverError(f"the {solver} solver is not installed", hint=f"pip install {needs}")
    deadline = called + time_limit if time_limit else None
    cuts: list[tuple[list[int], list[int]]] = []
    tolerances, spent = DEFAULT_TOLERANCES, 0.0
    while True:
        left = deadline - time.monotonic() if deadline else None
        if left is not None and left <= 0:
            return SolveResult("unknown", None, None, None, None, spent, solver, len(cuts))
        if solver == "HIGHS":
            result = _solve_highs(m, left, gap, threads, tolerances, cuts, None if cuts else built)
        elif solver == "Z3":  # exact: no tolerances (compiler/backends/z3)
            from tgolc.compiler.backends.z3.optimize import solve_exact
            result = solve_exact(m, left, cuts)
        else:
            result = _solve_cvxpy(m, solver, left, gap, threads, tolerances, cuts)
        spent += result.seconds
        result.seconds, result.excluded = spent, len(cuts)
        if result.values is None or executable is None or executable(m.decode(result.values)):
            return result
        if len(cuts) == MAX_REJECTED or (deadline and time.monotonic() > deadline):
            return SolveResult("unknown", None, None, None, None, spent, solver, len(cuts) + 1)
        cuts.append(_no_good(m.selectors(), result.values))
        tolerances = TIGHT_TOLERANCES


def _no_good(selectors: list[int], values) -> tuple[list[int], list[int]]:
    """The selectors at 1 and at 0 in values: the cut sum(ones) - sum(zeros) <= len(ones) - 1 excludes
    exactly that assignment of them."""
    ones = [c for c in selectors if values[c] > 0.5]
    return ones, [c for c in selectors if values[c] <= 0.5]


def _cut_rows(cuts, n: int):
    """The no-good cuts sum(ones) - sum(zeros) <= len(ones) - 1: their rows (rows.py) and right-hand sides."""
    import numpy as np
    from tgolc.compiler.backends.milp.rows import Rows

    rows = [{**dict.fromkeys(ones, 1.0), **dict.fromkeys(zeros, -1.0)} for ones, zeros in cuts]
    return Rows.of_dicts(rows, n), np.array([len(o) - 1.0 for o, _ in cuts])


def _restart_highs_pool() -> None:
    """Stop HiGHS's global thread pool, so that the next solve starts it with its own `threads`
    option (the user's, or HiGHS's default). Solves that leave `threads` at its default accept a
    pool of any size (the time-bound LPs do), solves that set it need a pool of that size."""
    import highspy

    highspy.Highs.resetGlobalScheduler(True)


# ---------------------------------------------------------------------------------------------
# HiGHS, directly
def closed_gap(tol: Tolerances) -> float:
    """The absolute gap at which a gap of 0 counts as closed. HiGHS's dual bound stays its integrality
    tolerance below the relaxations' objective (Dumas n40w60.001: incumbent 535, bound 534.999999 from the
    root on; 534.9999999 at a tolerance of 1e-7), so a smaller gap is closed only by an incumbent that
    uses the tolerance itself: asked for 1e-9, HiGHS searched 29 s for one, where the bound it had at the
    root already showed the incumbent optimal to within the tolerances every answer is found at."""
    return 2 * tol.integrality


def highs_options(gap: float, time_limit: float | None, threads: int | None,
                  tol: Tolerances = DEFAULT_TOLERANCES) -> dict:
    opts: dict = {"mip_rel_gap": gap, "mip_abs_gap": closed_gap(tol) if gap == 0 else 1e-6,
                  "mip_feasibility_tolerance": tol.integrality,
                  "primal_feasibility_tolerance": min(tol.feasibility, 1e-7)}  # HiGHS's LP default is 1e-7
    if time_limit:
        opts["time_limit"] = float(time_limit)
    if threads:
        opts["threads"] = int(threads)
    return opts


def _solve_highs(m, time_limit, gap, threads, tol: Tolerances = DEFAULT_TOLERANCES, cuts=(), lp=None) -> SolveResult:
    """`lp`: m without cuts as _highs_lp builds it, when the caller has it already."""
    import highspy
    import numpy as np

    called = time.monotonic()
    lp = _highs_lp(m, list(cuts)) if lp is None else lp
    if time_limit is not None:  # building the model is on the command's clock, not the solver's
        time_limit -= time.monotonic() - called
        if time_limit <= 0:
            return SolveResult("unknown", None, None, None, None, time.monotonic() - called, "HIGHS")
    _restart_highs_pool()
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    for name, value in highs_options(gap, time_limit, threads, tol).items():
        h.setOptionValue(name, value)
    start = time.monotonic()
    with quiet_stdout():
        passed = h.passModel(lp)
    if passed == highspy.HighsStatus.kError:  # HiGHS refuses the model (then reports it empty, not solved)
        raise SolverError("HiGHS refused the model: some of its numbers are out of the range it takes "
                          f"(the largest coefficient or bound is {_largest_number(lp):.3g})",
                          hint="numbers this large come from times or values that grow along the program (such as `3 * now` "
                               "at every step); "
                               "a smaller --horizon keeps them in range")
    with quiet_stdout():
        hint = getattr(m, "start", None)  # a MIP start (arcs.py, start.py): HiGHS checks it against the rows
        if hint:
            h.setSolution(len(hint), np.fromiter(hint.keys(), dtype=np.int32, count=len(hint)),
                          np.fromiter(hint.values(), dtype=np.float64, count=len(hint)))
        h.run()
    seconds = time.monotonic() - start
    info = h.getInfo()
    feasible = info.primal_solution_status == int(highspy.SolutionStatus.kSolutionStatusFeasible)
    values = np.array(h.getSolution().col_value) if feasible else None
    sign = 1.0 if m.sense == "min" else -1.0  # _highs_lp minimises -c for a maximisation
    is_mip = bool(np.any(m.integer))
    objective = sign * info.objective_function_value if feasible else None
    bound = sign * info.mip_dual_bound if is_mip else objective
    bounded = bool(np.all(np.isfinite(m.lower)) and np.all(np.isfinite(m.upper)))
    return highs_answer(h.getModelStatus().name, values, objective, bound, info.mip_gap, gap, is_mip, bounded, seconds,
                        closed_gap(tol))


HIGHS_LIMITS = frozenset({"kTimeLimit", "kIterationLimit", "kSolutionLimit", "kObjectiveBound", "kObjectiveTarget",
                          "kInterrupt", "kHighsInterrupt", "kMemoryLimit"})


def _largest_number(lp) -> float:
    import numpy as np
    finite = [abs(a[np.isfinite(a)]) for a in (np.asarray(lp.a_matrix_.value_), np.asarray(lp.col_cost_),
                                               np.asarray(lp.col_lower_), np.asarray(lp.col_upper_),
                                               np.asarray(lp.row_lower_), np.asarray(lp.row_upper_))]
    return max((float(a.max()) for a in finite if a.size), default=0.0)


def highs_answer(status: str, values, objective, bound, mip_gap, gap, is_mip: bool, bounded: bool,
                 seconds: float, closed: float = closed_gap(DEFAULT_TOLERANCES)) -> SolveResult:
    """HiGHS's model status (its enum name) and answer as a SolveResult. `values` is None unless HiGHS
    has a feasible primal solution; `bounded`: every column has finite bounds (so the MILP cannot be
    unbounded, and `kUnboundedOrInfeasible` means infeasible); `closed`: the absolute gap that counts as
    none (closed_gap)."""
    def result(kind, vals=values, obj=objective, bnd=bound, g=mip_gap):
        return SolveResult(kind, vals, obj, bnd, g, seconds, "HIGHS")

    if status == "kInfeasible" or (status == "kUnboundedOrInfeasible" and bounded):
        return result("infeasible", None, None, None, None)
    if status == "kModelEmpty":  # no column and no row: the empty schedule, cost 0
        return result("optimal", values if values is not None else (), 0.0, 0.0, 0.0)
    if status == "kOptimal" and values is not None:
        proven = not is_mip or mip_gap <= 1e-9 or abs(objective - bound) <= max(closed, 1e-6)
        return result("optimal", g=0.0, bnd=objective) if proven else result("feasible")
    if status in HIGHS_LIMITS:
        return result("feasible") if values is not None else result("unknown", None, None, bound, None)
    raise SolverError(f"HIGHS returned status {status}")


# ---------------------------------------------------------------------------------------------
# every other solver, through cvxpy
def _scipy(A):
    """A matrix of the model as scipy takes it (backends/milp/rows.py's Rows, or scipy's own)."""
    from tgolc.compiler.backends.milp.rows import Rows
    return A.scipy() if isinstance(A, Rows) else A


def _solve_cvxpy(m, solver, time_limit, gap, threads, tol: Tolerances = DEFAULT_TOLERANCES, cuts=()) -> SolveResult:
    import warnings

    import cvxpy as cp
    import numpy as np

    n = len(m.names)
    ints = np.flatnonzero(m.integer)
    conts = np.flatnonzero(~m.integer)
    xb = cp.Variable(len(ints), boolean=True) if len(ints) else None
    xc = cp.Variable(len(conts)) if len(conts) else None

    def full(A):
        A = _scipy(A)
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
        A_cut, b_cut = _cut_rows(list(cuts), n)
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
    opts = CVXPY_SOLVERS[solver].options(gap, time_limit, threads, tol)
    start = time.monotonic()
    try:
        with quiet_stdout(), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "solution may be inaccurate": every schedule is re-timed exactly and checked
            prob.solve(solver=getattr(cp, solver), **opts)
    except cp.error.SolverError as e:
        if time_limit and solver == "SCIP":  # SCIP raises at a time limit with no incumbent
            return SolveResult("unknown", None, None, None, None, time.monotonic() - start, solver)
        raise SolverError(f"{solver} failed: {e}") from None
    seconds = time.monotonic() - start
    return _result(prob, m, xb, xc, ints, conts, n, solver, seconds, gap)


def _reported_gap(solver: str, stats) -> float | None:
    """The relative gap the solver itself reports (through cvxpy's extra_stats: the solver's model)."""
    try:
        if solver == "SCIP":
            return float(stats.getGap())
        if solver == "GUROBI":
            return float(stats.MIPGap)
    except (AttributeError, TypeError, ValueError):  # the solver's own API, version dependent: no gap known
        return None
    return None


def _result(prob, m, xb, xc, ints, conts, n, solver, seconds, gap) -> SolveResult:
    import cvxpy as cp
    import numpy as np

    status = prob.status
    stats = prob.solver_stats.extra_stats if prob.solver_stats is not None else None
    if status in (cp.INFEASIBLE, getattr(cp, "INFEASIBLE_OR_UNBOUNDED", "infeasible_or_unbounded")):
        return SolveResult("infeasible", None, None, None, None, seconds, solver)
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE, cp.USER_LIMIT):
        if status == cp.USER_LIMIT or xb is None or xb.value is None:
            return SolveResult("unknown", None, None, None, None, seconds, solver)
        raise SolverError(f"{solver} returned status {status}")
    has_incumbent = (xb is None or xb.value is not None) and (xc is None or xc.value is not None)
    if not has_incumbent:
        return SolveResult("unknown", None, None, None, None, seconds, solver)
    values = np.zeros(n)
    if xb is not None:
        values[ints] = xb.value
    if xc is not None:
        values[conts] = xc.value
    obj = float(prob.value) if prob.value is not None else None
    mip_gap = _reported_gap(solver, stats)
    # a solver stops at the gap it was given and calls that optimal: only a closed gap is proven
    closed = status == cp.OPTIMAL and (gap == 0 or (mip_gap is not None and mip_gap <= 1e-9))
    if closed:
        return SolveResult("optimal", values, obj, obj, 0.0, seconds, solver)
    return SolveResult("feasible", values, obj, None, mip_gap, seconds, solver)
