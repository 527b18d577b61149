"""Why a program has no execution: the least relaxation of its tests and preconditions that gives one.

In: a resolved model, its objective and the most actions to consider. Out: an `Explanation`: the
constructs to relax (place, what, by how much), the schedule that would then exist, and whether that
relaxation is proven the least. The model is the elastic step encoding (backends/milp/elastic.py),
solved lexicographically in three phases:
  1. fewest constructs whose logical conditions are dropped, then fewest violated linear rows
     (one solve: weight (rows + 1) on each drop, 1 on each violated row);
  2. those counts fixed, the least total amount of violation;
  3. that amount fixed, the program's own objective: the schedule shown.
"least" is claimed only when phases 1 and 2 are solved to optimality over a model whose time bound
is proven; otherwise the answer is "a relaxation". The schedule is one of the relaxed program (each
reported row loosened by its amount): that program's optimum is at least as good as the one shown.
The arc encoding has no elastic form: explanations always use the step encoding.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from fractions import Fraction

from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.passes.numargs import shown_action
from tgolc.compiler.semantics import ir

TOLERANCE = 1e-6  # a slack below this is no violation (solver tolerances); amounts are rounded to the data's grid


@dataclass(frozen=True)
class Relaxation:
    """One construct to relax: `amount` more on its linear rows (`rows`: (row shown, amount)), or
    `dropped` (its logical conditions cannot hold)."""

    kind: str  # "test" | "precondition"
    span: object  # source.Span | None
    what: str  # "the test (p = sue, t1 = 0, t2 = 8)", "the precondition of work(t2)"
    amount: Fraction | None  # None: dropped
    rows: tuple[tuple[str, Fraction], ...] = ()

    @property
    def change(self) -> str:
        return "must not be required (its conditions on fluents fail)" if self.amount is None else \
            f"must allow {self.amount} more"

    def to_json(self) -> dict:
        span = self.span
        return {"file": _path(span.file.path) if span else None, "line": span.line if span else None,
                "col": span.column if span else None, "construct": self.what,
                "kind": "dropped" if self.amount is None else "amount",
                "amount": None if self.amount is None else str(self.amount),
                "rows": [{"row": r, "amount": str(a)} for r, a in self.rows]}


@dataclass
class Explanation:
    status: str  # least | relaxation | none | unknown
    horizon: int
    relaxations: list[Relaxation] = field(default_factory=list)
    schedule: list[tuple[str, Fraction]] = field(default_factory=list)  # (action, time)
    objective_name: str = "makespan"
    objective: Fraction | None = None
    message: str = ""
    time_bound: float | None = None  # every time of the elastic model lies within it (a stated limit)

    def headline(self) -> str:
        if self.status in ("none", "unknown"):
            return self.message
        n = len(self.relaxations)
        which = "the least relaxation" if self.status == "least" else "a relaxation (not proven the least)"
        return (f"{which} that gives an execution of at most {self.horizon} actions changes {n} construct"
                f"{'' if n == 1 else 's'}" + (f" ({self.message})" if self.message else ""))

    def render(self, short: bool = False) -> str:
        lines = [("why: " if short else "") + self.headline()]
        for r in self.relaxations:
            place = f"{_path(r.span.file.path)}:{r.span.line}:{r.span.column}: " if r.span else ""
            lines.append(f"{place}{r.what} {r.change}")
            if not short:
                if r.span:
                    lines.append(r.span.excerpt())
                lines.extend(f"    its ground row `{row}` is violated by {amount}" for row, amount in r.rows)
        if short:
            if self.relaxations:
                lines.append("(tgolc compile --explain shows the rows and the schedule then)")
            return "\n".join(lines)
        if self.relaxations or self.status in ("least", "relaxation"):
            value = f" ({self.objective_name} = {self.objective})" if self.objective is not None else ""
            lines.append(f"then this schedule exists{value}:")
            lines.extend(f"    {str(t):>8}  {a}" for a, t in self.schedule)
        return "\n".join(lines)

    def to_json(self) -> dict:
        return {"status": self.status, "message": self.headline(), "horizon_actions": self.horizon,
                "relaxations": [r.to_json() for r in self.relaxations],
                "schedule": [{"action": a, "time": str(t)} for a, t in self.schedule],
                "objective": None if self.objective is None else str(self.objective), "time_bound": self.time_bound}


def explain_model(model: ir.Model, objective: tuple, horizon: int | None = None, solver: str = "HIGHS",
                  deadline: Deadline = NO_DEADLINE) -> Explanation:
    """The explanation of a program with no execution of at most `horizon` actions (None: as many as
    its executions can have, when that is bounded)."""
    from tgolc.compiler.backends.milp.elastic import encode_elastic
    from tgolc.compiler.backends.milp.encode import EPS, has_strict
    from tgolc.compiler.passes.ground import ground
    from tgolc.compiler.passes.horizon import action_bounds
    from tgolc.compiler.passes.timebounds import time_bound

    aut = ground(model, deadline=deadline, horizon=horizon)  # a return stack deeper than 64 frames: within it
    shortest, longest = action_bounds(aut, "actions")
    if shortest is None:
        return Explanation("none", horizon or 0, message="no explanation: no path of the program's control graph "
                           "ends (a test or precondition false in every state, such as `?(false)`, is removed by "
                           "grounding, before the elastic model could relax it)")
    if horizon is None:
        horizon = longest
    if horizon is None:
        return Explanation("unknown", 0, message="no explanation: the program's executions are not provably "
                           "bounded (give --horizon to explain it within that many actions)")
    em = encode_elastic(aut, max(horizon, 1), objective, deadline)
    # the margin as the step encoding would judge it, read off the automaton before its guards are wrapped
    em.milp.margin_proven = not has_strict(aut) or EPS <= time_bound(aut, max(horizon, 1)).margin
    return _Phases(em, solver, deadline, _grid(aut)).run(horizon, objective)


@dataclass
class _Phases:
    em: object  # elastic.ElasticModel
    solver: str
    deadline: Deadline
    grid: int  # amounts and times are multiples of 1/grid (the data's common denominator)

    def solve(self, milp):
        from tgolc.compiler.backends.milp import backend
        return backend.solve(milp, self.solver, self.deadline.rest("solving the elastic model"))

    def run(self, horizon: int, objective: tuple) -> Explanation:
        import numpy as np

        em, milp = self.em, self.em.milp
        n = milp.lower.size
        relax, violated, slack = list(em.relax.values()), list(em.violated.values()), list(em.slack.values())
        counts = np.zeros(n)
        counts[relax] = len(violated) + 1.0
        counts[violated] = 1.0
        first = self.solve(replace(milp, c=counts, sense="min"))
        if first.status == "infeasible":
            return Explanation("none", horizon, message=f"no relaxation of the tests and preconditions gives an "
                               f"execution of at most {horizon} actions")
        if first.values is None:
            return Explanation("unknown", horizon, message="no explanation: the time limit was reached first")
        fixed = _with_row(milp, counts, round(first.objective) + 0.5)
        amounts = np.zeros(n)
        amounts[slack] = 1.0
        second = self.solve(replace(fixed, c=amounts, sense="min"))
        best = second if second.values is not None else first
        total = float(amounts @ best.values)
        third = self.solve(_with_row(fixed, amounts, total + TOLERANCE * (1 + total)))
        final = third if third.values is not None else best
        from tgolc.compiler.backends.milp.encode import EPS

        # the least only when both solves are optimal, the time bound is proven, and the strict inequalities'
        # margin (encode.EPS) loses no execution: else a window narrower than the margin looks violated
        proven = (first.status == "optimal" and second.status == "optimal" and milp.bound_proven
                  and milp.margin_proven)
        notes = ([] if milp.bound_proven else [f"times within the model's bound {milp.bound:g}, which is assumed"]) + \
            ([] if milp.margin_proven else [f"strict inequalities kept {EPS:g} apart, so a narrower window may "
                                            "need less or no relaxation"])
        note = "; ".join(notes)
        out = Explanation("least" if proven else "relaxation", horizon, self.relaxations(final.values),
                          self.schedule(final.values), _objective_name(objective), message=note,
                          time_bound=milp.bound)
        if third.values is not None and objective[0] != "none":
            out.objective = self.exact(third.objective)
        return out

    def relaxations(self, values) -> list:
        em, out = self.em, []
        rows: dict = {}
        for row, col in em.slack.items():
            if values[col] > TOLERANCE:
                rows.setdefault(row.construct, []).append((row, self.exact(values[col])))
        dropped = {c for c, col in em.relax.items() if values[col] > 0.5}
        for c in sorted(set(rows) | dropped, key=_order):
            found = rows.get(c, [])
            amount = None if c in dropped else sum((a for _, a in found), Fraction(0))
            shown = tuple((_shown_row(row, em.milp), a) for row, a in found)
            out.append(Relaxation(c.kind, c.span, _what(c), amount, shown))
        return out

    def schedule(self, values) -> list:
        milp = self.em.milp
        chosen = sorted(((k, e) for col, k, e in milp.x_cols if values[col] > 0.5), key=lambda t: t[0])
        return [(shown_action(a), self.exact(values[milp.tau_cols[k + 1]])) for k, e in chosen for a in e.actions]

    def exact(self, value: float) -> Fraction:
        """A solver's value on the data's grid (1/grid), or the nearest simple fraction off it."""
        on_grid = Fraction(round(value * self.grid), self.grid)
        return on_grid if abs(float(on_grid) - value) <= TOLERANCE * (1 + abs(value)) else \
            Fraction(value).limit_denominator(10**6)


def _with_row(milp, coeffs, rhs: float):
    """milp with the row coeffs . x <= rhs."""
    import numpy as np
    from tgolc.compiler.backends.milp.rows import Rows
    row = Rows.of_dicts([{int(i): float(coeffs[i]) for i in np.flatnonzero(coeffs)}], len(coeffs))
    return replace(milp, A_ub=Rows.stack([Rows.of(milp.A_ub), row], len(coeffs)), b_ub=np.append(milp.b_ub, rhs))


def _grid(aut) -> int:
    denominators = [Fraction(x).denominator for x in (*aut.constants, aut.model.start)]
    d = math.lcm(1, *denominators)
    return d if d <= 10**6 else 1


def _objective_name(objective: tuple) -> str:
    return objective[0] if objective[0] != "expr" else "objective"


def _order(c) -> tuple:
    s = c.span
    return (_path(s.file.path) if s else "", s.line if s else 0, s.column if s else 0, str(c.action or ""),
            str(c.where))


def _what(c) -> str:
    if c.kind == "precondition":
        return f"the precondition of {shown_action(c.action)}"
    where = ", ".join(f"{name} = {value}" for name, value in c.where)
    return f"the test ({where})" if where else "the test"


def _shown_row(row, milp) -> str:
    """`wait <= -8`: the ground row with its constant on the right."""
    from tgolc.compiler.semantics.automaton import NOW, TIME, FluentSymbol
    terms = []
    for sym, c in row.lin.coeffs.items():
        name = "now" if sym is NOW else "time" if sym is TIME else \
            f"{sym.fluent}{_args(sym.key)}" if isinstance(sym, FluentSymbol) else \
            getattr(getattr(sym, "var", None), "name", str(sym))
        sign = "-" if c < 0 else "+"
        size = "" if abs(c) == 1 else f"{abs(c)}*"
        terms.append(f"{sign} {size}{name}")
    lhs = " ".join(terms).lstrip("+ ")
    if lhs.startswith("- "):
        lhs = "-" + lhs[2:]
    return f"{lhs or '0'} {'<' if row.strict else '<='} {-row.lin.const}"


def _args(key) -> str:
    return f"({', '.join(map(str, key))})" if key else ""


def _path(path: str) -> str:
    """A file's path as shown: relative to the working directory when it lies below it (no machine paths)."""
    try:
        rel = os.path.relpath(path)
    except ValueError:
        return path
    return path if rel.startswith("..") else rel
