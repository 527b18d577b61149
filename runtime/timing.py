"""Exact times for one branch of a timeline: feasibility, deviations, chosen times, ranges.

In: a `Branch` (runtime/timeline.py) and `Facts`: observed times by action index, and the links
dropped by deviations. Out: exact rationals. HiGHS (runtime/lp.py) only proposes candidates; a
candidate counts once it is *proved*: all its variables snapped to rationals satisfy every
constraint exactly (checked in Fractions), and z3 finds nothing lexicographically better (a
better objective, or the same objective and an earlier first differing time). When the proof
fails (a strict inequality on the boundary, a system without a least solution), the exact
method runs: the store's chooseTimes (runtime/store.py) on the same constraints.

Chosen times follow the compiler's rule (runtime/retime.py): the objective at its optimum first,
then the paper's chooseTimes (each time as early as possible, first to last); `latest` is the
mirror image (each as late as possible, first to last), the objective still at its optimum.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import z3
from tgolc.compiler.semantics.linear import Lin
from tgolc.runtime.lp import FloatLP, exact_completion, snap
from tgolc.runtime.store import _fraction, z3_choose_times
from tgolc.runtime.timeline import Branch, Deviation


@dataclass(frozen=True)
class Facts:
    """What has happened: observed times (action index -> time) and links dropped by deviations."""

    observed: tuple[tuple[int, Fraction], ...] = ()
    deviated: frozenset[int] = frozenset()

    @property
    def times(self) -> dict[int, Fraction]:
        return dict(self.observed)

    def add(self, k: int, time: Fraction, deviation: Deviation | None) -> Facts:
        dev = self.deviated | {k} if deviation is not None else self.deviated
        return Facts(self.observed + ((k, time),), dev)


@dataclass(frozen=True)
class Extreme:
    """The least (greatest) value of an expression. value None: unbounded; attained False: an
    infimum (supremum) that a strict inequality leaves open."""

    value: Fraction | None
    attained: bool = True


@dataclass
class Chosen:
    times: dict[int, Fraction]  # action index -> time, for every action not observed
    objective: Fraction | None
    method: str  # "lp+proof" | "exact"
    notes: list[str] = field(default_factory=list)


_NUMERALS: dict[Fraction, z3.ArithRef] = {}


def z3_val(v: Fraction) -> z3.ArithRef:
    v = Fraction(v)
    if v not in _NUMERALS:
        if len(_NUMERALS) > 100_000:
            _NUMERALS.clear()
        _NUMERALS[v] = z3.RealVal(f"{v.numerator}/{v.denominator}")
    return _NUMERALS[v]


class BranchTimes:
    """z3 (and a float LP for candidates) over one branch; observations and links are toggles."""

    def __init__(self, branch: Branch, sense: str | None):
        self.branch = branch
        self.sense = sense if branch.objective is not None else None  # "min" | "max" | None
        store = branch.store
        self.exprs = [store.z3_constraint(c) for c in branch.constraints]
        self.T = [store.z3(t) for t in branch.times]
        self.obj = store.z3(branch.objective) if self.sense else None
        self.links = {c.label.step: i for i, c in enumerate(branch.constraints) if c.label.kind == "link"}
        self.time_var = {next(iter(t.coeffs)): k for k, t in enumerate(branch.times) if len(t.coeffs) == 1}
        self.solver = z3.SimpleSolver()
        self.link_lits: dict[int, z3.BoolRef] = {}
        for c, e in zip(branch.constraints, self.exprs):
            if c.label.kind == "link":
                lit = self.link_lits[c.label.step] = z3.Bool(f"link{c.label.step}")
                self.solver.add(z3.Implies(lit, e))
            else:
                self.solver.add(e)
        self.obs_lits: dict[tuple[int, Fraction], z3.BoolRef] = {}
        self._lp: FloatLP | None = None
        self._rows: list[_IntRow] | None = None

    @property
    def n(self) -> int:
        return len(self.T)

    # ------------------------------------------------------------- feasibility
    def obs_lit(self, k: int, v: Fraction) -> z3.BoolRef:
        if (k, v) not in self.obs_lits:
            lit = self.obs_lits[(k, v)] = z3.Bool(f"obs{k}={v}")
            self.solver.add(z3.Implies(lit, self.T[k] == z3_val(v)))
        return self.obs_lits[(k, v)]

    def assumptions(self, facts: Facts) -> list:
        links = [lit for k, lit in self.link_lits.items() if k not in facts.deviated]
        return links + [self.obs_lit(k, v) for k, v in facts.observed]

    def feasible(self, facts: Facts, extra=()) -> bool:
        assumptions = self.assumptions(facts)  # before push: new observation literals must outlive the scope
        self.solver.push()
        try:
            self.solver.add(*extra)
            return self.solver.check(*assumptions) == z3.sat
        finally:
            self.solver.pop()

    def deviation(self, facts: Facts, k: int, v: Fraction) -> Deviation | None:
        """Observing action k at v is a deviation when the program states its time as a function
        of the times of earlier actions alone (a duration, as `t + delta`) and that gives another
        value. A time that goes through a choice (`t + wait`) is never a deviation."""
        known = facts.times
        lin = self.branch.program_times[k]
        values = {}
        for var in lin.coeffs:
            j = self.time_var.get(var)
            if j is None or j >= k or j not in known:
                return None
            values[var] = known[j]
        expected = lin.substitute(values).const
        return Deviation(k, expected, v) if expected != v else None

    # ------------------------------------------------------------- the exact store (fallback, ranges)
    def exact_assertions(self, facts: Facts, extra=()) -> list:
        """z3 assertions of exactly the active constraints (for chooseTimes and ranges)."""
        keep = [e for c, e in zip(self.branch.constraints, self.exprs)
                if not (c.label.kind == "link" and c.label.step in facts.deviated)]
        return [*keep, *[self.T[k] == z3_val(v) for k, v in facts.observed], *extra]

    def extreme(self, facts: Facts, expr, maximise: bool, extra=()) -> Extreme | None:
        """The exact least (greatest) value of a z3 expression; None: no solution at all."""
        opt = z3.Optimize()
        opt.add(*self.exact_assertions(facts, extra))
        h = opt.maximize(expr) if maximise else opt.minimize(expr)
        if opt.check() != z3.sat:
            return None
        bound = h.upper() if maximise else h.lower()
        text = str(bound)
        if "oo" in text:
            return Extreme(None, False)
        if "epsilon" in text:
            return Extreme(_fraction(z3.substitute(bound, *[(c, z3.RealVal(0)) for c in _epsilons(bound)])), False)
        return Extreme(_fraction(bound), True)

    def optimum(self, facts: Facts) -> Extreme | None:
        if self.obj is None:
            return Extreme(None, False) if self.feasible(facts) else None
        return self.extreme(facts, self.obj, self.sense == "max")

    def objective_bound(self, value: Fraction | None) -> list:
        """'the objective is no worse than value' as z3 constraints."""
        if self.obj is None or value is None:
            return []
        return [self.obj >= z3_val(value)] if self.sense == "max" else [self.obj <= z3_val(value)]

    def first_conflict(self, facts: Facts):
        """The label of the first constraint, in the order the program states them, that cannot
        hold given the facts (None if all can): what no longer fits, as the checker would see it."""
        solver = z3.Solver()
        solver.add(*[self.T[k] == z3_val(v) for k, v in facts.observed])
        if solver.check() != z3.sat:
            return None
        for c, e in zip(self.branch.constraints, self.exprs):
            if c.label.kind == "link" and c.label.step in facts.deviated:
                continue
            solver.add(e)
            if solver.check() == z3.unsat:
                return c.label
        return None

    def time_range(self, facts: Facts, k: int, bound: list) -> tuple[Extreme | None, Extreme | None]:
        return self.extreme(facts, self.T[k], False, bound), self.extreme(facts, self.T[k], True, bound)

    # ------------------------------------------------------------- chosen times
    def choose(self, facts: Facts, policy: str = "earliest") -> Chosen | None:
        """Times for every action not observed (see the module docstring). None: no solution."""
        rest = [k for k in range(self.n) if k not in facts.times]
        cand = self.candidate(facts, rest, policy)
        if cand is not None and self.no_better(facts, rest, cand, policy):
            times, value = cand
            return Chosen(times, value, "lp+proof")
        if not self.feasible(facts):
            return None
        return self.choose_exact(facts, rest, policy)

    def lp(self) -> FloatLP:
        if self._lp is None:
            b = self.branch
            self._lp = FloatLP(b.constraints, b.times, b.objective if self.obj is not None else None)
        return self._lp

    def candidate(self, facts: Facts, rest: list[int], policy: str):
        """Float LP (objective first, then the least or greatest sum of the free times), snapped
        and checked exactly in rationals; None if it is not an exact solution."""
        lp = self.lp()
        lp.relax({self.links[k] for k in facts.deviated if k in self.links})
        lp.fix_times({k: facts.times.get(k) for k in range(self.n)})
        if self.obj is not None:
            sol = lp.solve({}, 1.0, self.sense == "max")
            if sol is None:
                return None
            lp.bound_objective(lp.value(sol, self.branch.objective), self.sense == "max")
        sol = lp.solve({k: 1.0 for k in rest}, maximise=policy == "latest")
        lp.bound_objective(None)
        if sol is None:
            return None
        values = {key: snap(sol[col]) for key, col in lp.col.items()}
        if not self.exactly_satisfied(facts, values):
            values = exact_completion(self.equalities(facts), {key: sol[col] for key, col in lp.col.items()}, 1e-7)
            if not self.exactly_satisfied(facts, values):
                return None
        value = _eval(self.branch.objective, values) if self.obj is not None else None
        return {k: _eval(self.branch.times[k], values) for k in rest}, value

    def equalities(self, facts: Facts) -> list[Lin]:
        """The observations first (they fix times), then the branch's equalities (without dropped links)."""
        eqs = [self.branch.times[k] - Lin.num(v) for k, v in facts.observed]
        return eqs + [c[0] for c in self.branch.constraints
                      if c[1] == "=" and not (c.label.kind == "link" and c.label.step in facts.deviated)]

    def exactly_satisfied(self, facts: Facts, values: dict) -> bool:
        """Every active constraint holds at these rational values (integer arithmetic when it can)."""
        if self._rows is None:
            self._rows = [_IntRow(c) for c in self.branch.constraints]
        integral = all(v.denominator == 1 for v in values.values())
        ints = {k: v.numerator for k, v in values.items()} if integral else values
        for c, row in zip(self.branch.constraints, self._rows):
            if c.label.kind == "link" and c.label.step in facts.deviated:
                continue
            if not row.holds(ints):
                return False
        return all(_eval(self.branch.times[k], values) == v for k, v in facts.observed)

    def no_better(self, facts: Facts, rest: list[int], cand, policy: str) -> bool:
        """z3: no solution is lexicographically better than the candidate (objective, then times).
        First the stronger claim that is cheap to state: no solution has a better objective, and
        none with this objective has any time earlier (latest: later) than the candidate's, i.e.
        it is the least (greatest) solution, hence the lexicographic one."""
        times, value = cand
        bound = self.objective_bound(value)
        tighter = [self.T[k] > z3_val(times[k]) if policy == "latest" else self.T[k] < z3_val(times[k]) for k in rest]
        if value is not None:
            tighter.append(self.improves(value))
        if not tighter or not self.feasible(facts, bound + [z3.Or(*tighter)]):
            return True
        if value is not None and self.feasible(facts, [self.improves(value)]):
            return False
        return not self.feasible(facts, bound + [self.lex_better(rest, times, policy)])

    def improves(self, value: Fraction):
        v = z3_val(value)
        return self.obj > v if self.sense == "max" else self.obj < v

    def lex_better(self, rest: list[int], times: dict, policy: str):
        cases, equal = [], z3.BoolVal(True)
        for k in rest:
            v = z3_val(times[k])
            cases.append(z3.And(equal, self.T[k] > v if policy == "latest" else self.T[k] < v))
            equal = z3.And(equal, self.T[k] == v)
        return z3.Or(*cases)

    def choose_exact(self, facts: Facts, rest: list[int], policy: str) -> Chosen:
        """The store's chooseTimes on the active constraints (exact; handles strict inequalities)."""
        sign = Fraction(-1 if policy == "latest" else 1)
        lins: list[Lin] = []
        if self.obj is not None:
            lins.append(self.branch.objective.scale(Fraction(-1 if self.sense == "max" else 1)))
        lins += [self.branch.times[k].scale(sign) for k in rest]
        chosen = z3_choose_times(self.exact_assertions(facts), lins, self.branch.store.z3)
        value = None
        if self.obj is not None:
            value = chosen.pop(0).value * (-1 if self.sense == "max" else 1)
        notes = []
        for k, c in zip(rest, chosen):
            if not c.attained:
                what = "its time is unbounded" if c.infimum is None else \
                    f"the bound {c.infimum * sign} is not attained (a strict inequality)"
                notes.append(f"action {k + 1}: {what}; chose {c.value * sign}")
        return Chosen({k: c.value * sign for k, c in zip(rest, chosen)}, value, "exact", notes)


def _eval(lin: Lin, values: dict) -> Fraction:
    return lin.const + sum(c * values[k] for k, c in lin.coeffs.items())


_TESTS = {"<=": lambda v: v <= 0, "<": lambda v: v < 0, "=": lambda v: v == 0, "!=": lambda v: v != 0}


class _IntRow:
    """A constraint scaled to integer coefficients (by the lcm of its denominators): the sign of
    its value is unchanged, and with integer values it is evaluated in integers."""

    def __init__(self, c):
        lin, op = c
        scale = math.lcm(lin.const.denominator, *[v.denominator for v in lin.coeffs.values()])
        self.terms = [(k, int(v * scale)) for k, v in lin.coeffs.items()]
        self.const = int(lin.const * scale)
        self.test = _TESTS[op]

    def holds(self, values: dict) -> bool:
        return self.test(self.const + sum(c * values[k] for k, c in self.terms))


def _epsilons(e) -> list:
    out, stack = [], [e]
    while stack:
        x = stack.pop()
        if z3.is_const(x) and "epsilon" in str(x):
            out.append(x)
        stack.extend(x.children())
    return out
