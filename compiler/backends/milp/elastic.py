"""The elastic model: the step encoding of a program whose tests and preconditions may be violated, at a cost.

In: an `Automaton` as grounded (passes/ground.py, not chain-compressed: one edge per test or action, each
with its span), a horizon in actions and an objective. Out: an `ElasticModel`: the step MILP
(encode.py) in which each *construct* -- one instance of a test (its own variables' values, `Eps.where`)
or the precondition of one ground action -- has
  s[c,l] >= 0  for each of its linear rows `l <= 0` (`=` both ways, `<` with its margin), how far that
               row may be violated: `sel = 1 -> l <= s[c,l]`, one column for every step and edge the
               same ground row is encoded on;
  v[c,l]       binary, s[c,l] > 0 only if v[c,l] = 1 (s[c,l] <= U v[c,l], U the row's largest value);
  r[c]         binary, its logical conditions (fluent literals, `!=`, disjunctions) are dropped: they
               hold on a copy z of the selector, z >= sel - r[c].
Every other row of the step encoding stays: flow, times never going back, the actions' times, register
bindings, successor state axioms. The analyses that prune the step encoding by the guards (edge time
bounds, reachability, once-edges, lasting tests) must not see the guards, which no longer bind: each
edge's guard is wrapped in a `Relaxable`, a form those analyses do not read (they read `RLin`, `RLit`,
`RAnd`, `ROr` and anything with `args`), and only `ElasticEncoder._guard` unwraps it.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from tgolc.compiler.backends.milp.encode import Builder, Encoder, MilpModel, add_coeffs
from tgolc.compiler.backends.milp.rows import Rows
from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.semantics.automaton import TRUE, Automaton, GroundAction, RAnd, RLin
from tgolc.compiler.semantics.linear import Lin
from tgolc.compiler.source import Span


@dataclass(frozen=True)
class Construct:
    """One thing the elastic model may relax: a test instance, or the precondition of a ground action."""

    kind: str  # "test" | "precondition"
    span: Span | None  # the test, or the action's `poss` formula
    action: GroundAction | None = None  # the precondition's action
    where: tuple = ()  # the test's own variables: (name, object or number)


@dataclass(frozen=True)
class Relaxable:
    """An edge's guard that the elastic encoder may violate (no `args`: the pruning analyses skip it)."""

    construct: Construct
    condition: object


@dataclass(frozen=True)
class Row:
    """One ground linear row of a construct: `lin <= 0` (`lin < 0` when strict)."""

    construct: Construct
    lin: Lin
    strict: bool = False


@dataclass
class ElasticModel:
    milp: MilpModel  # its objective is the program's own (explain.py's phases replace it)
    slack: dict[Row, int]  # s[c,l]
    violated: dict[Row, int]  # v[c,l]
    relax: dict[Construct, int]  # r[c]


def relaxable(aut: Automaton) -> Automaton:
    """The same automaton with every non-trivial guard wrapped in a `Relaxable` naming its construct."""
    poss = {name: a.poss for name, a in aut.model.actions.items()}
    nodes = []
    for n in aut.nodes:
        eps = [replace(e, guard=_wrap(e.guard, Construct("test", e.span, where=e.where))) for e in n.eps]
        acts = [replace(e, guard=_wrap(e.guard, Construct("precondition", getattr(poss.get(e.action.name), "span", None)
                                                          or e.span, e.action))) for e in n.acts]
        nodes.append(replace(n, eps=eps, acts=acts))
    return Automaton(aut.model, nodes, aut.root, aut.effects, aut.registers, aut.constants)


def _wrap(guard, construct: Construct):
    return guard if guard == TRUE else Relaxable(construct, guard)


class ElasticEncoder(Encoder):
    """The step encoder (encode.Encoder) with the guards of a `relaxable` automaton made elastic."""

    def __init__(self, aut: Automaton, horizon: int, objective, deadline: Deadline = NO_DEADLINE):
        super().__init__(aut, horizon, objective, deadline=deadline)
        self.slack: dict[Construct, int] = {}
        self.relax: dict[Construct, int] = {}

    def _guard(self, sel: int, r, k: int) -> None:
        if isinstance(r, Relaxable):
            self.elastic(sel, self._simplify(r.condition), k, r.construct)
        else:
            super()._guard(sel, r, k)

    def elastic(self, sel: int, r, k: int, c: Construct) -> None:
        """sel = 1 -> r, each linear row of r up to s[c], its logical parts unless r[c] = 1."""
        if isinstance(r, RAnd):
            for a in r.args:
                self.elastic(sel, a, k, c)
        elif isinstance(r, RLin) and r.op != "!=":
            coeffs, const = self.lin(r.lin, k)
            if r.op in ("<=", "="):
                self.soft_le(sel, coeffs, const, self.slack_column(Row(c, r.lin)))
            if r.op == "=":
                self.soft_le(sel, {col: -v for col, v in coeffs.items()}, -const, self.slack_column(Row(c, -r.lin)))
            if r.op == "<":
                self.soft_le(sel, coeffs, const + self.margin(r.lin), self.slack_column(Row(c, r.lin, True)))
        else:  # a literal, `!=` or a disjunction: held on z >= sel - r[c]
            z = self.b.binary(f"held[{k}]")
            self.b.le({sel: 1.0, self.relax_column(c): -1.0, z: -1.0}, 0.0)
            super()._guard(z, r, k)

    def soft_le(self, sel: int, coeffs: dict[int, float], const: float, s: int) -> None:
        """sel = 1 -> coeffs.x + const <= s, big-M from the row's own bounds (s's bound grows to cover it)."""
        _, hi = self.b.interval(coeffs, const)
        if hi <= 1e-12:
            return
        self.b.upper[s] = max(self.b.upper[s], hi)
        self.b.le(add_coeffs(coeffs, {sel: hi, s: -1.0}), hi - const)

    def slack_column(self, row: Row) -> int:
        if row not in self.slack:
            self.slack[row] = self.b.col(f"slack[{len(self.slack)}]", 0.0, 0.0)  # its bound: soft_le
        return self.slack[row]

    def relax_column(self, c: Construct) -> int:
        if c not in self.relax:
            self.relax[c] = self.b.binary(f"relax[{len(self.relax)}]")
        return self.relax[c]


def encode_elastic(aut: Automaton, horizon: int, objective, deadline: Deadline = NO_DEADLINE) -> ElasticModel:
    """The elastic MILP of the executions of at most `horizon` actions of `aut` (grounded, not compressed)."""
    enc = ElasticEncoder(relaxable(aut), horizon, objective, deadline)
    milp = enc.build()
    violated = {row: milp.lower.size + i for i, row in enumerate(enc.slack)}
    rows = [{s: 1.0, violated[row]: -float(milp.upper[s])} for row, s in enc.slack.items()]  # s <= U v
    return ElasticModel(_extended(milp, len(violated), rows), enc.slack, violated, enc.relax)


def _extended(milp: MilpModel, binaries: int, rows: list[dict[int, float]]) -> MilpModel:
    """milp with `binaries` more binary columns and the rows `row . x <= 0`."""
    n = milp.lower.size + binaries
    A_ub = Rows.stack([Rows.of(milp.A_ub).widened(n), Builder.matrix(rows, n)], n)
    A_eq = Rows.of(milp.A_eq).widened(n)
    stats = milp.stats | {"encoding": "elastic steps", "variables": n, "binaries": milp.stats["binaries"] + binaries,
                          "rows": A_ub.shape[0] + A_eq.shape[0], "nonzeros": int(A_ub.nnz + A_eq.nnz)}
    return replace(milp, names=milp.names + [f"violated[{i}]" for i in range(binaries)],
                   lower=np.append(milp.lower, np.zeros(binaries)), upper=np.append(milp.upper, np.ones(binaries)),
                   integer=np.append(milp.integer, np.ones(binaries, dtype=bool)), A_ub=A_ub,
                   b_ub=np.append(milp.b_ub, np.zeros(len(rows))), A_eq=A_eq, c=np.append(milp.c, np.zeros(binaries)),
                   stats=stats)
