"""The exact search over the arc model: a proof of the optimum (makespan) or of there being no execution,
for the programs in arc form whose every edge's feasible times only shrink as `now` grows.

In: an ArcForm (arcform.py: its analysis, once-groups and slack registers; no MILP is built) of a
program in arc form, the objective `makespan` or `none`, and the most actions (the horizon) or None.
Out: an `Outcome`: `proven` with the path that is the optimum (or any execution, for `none`), or with
no path (no execution within the horizon); or not proven (a budget ran out), with the best path found,
which the MILP then gets as its start (backend.py passes it to HiGHS).

When it applies (`refusal` says why not). Every edge's rows, after the arc encoding's substitutions (the
chain's bindings, the slack solved from the time equation: ArcEncoder.slack), are over TIME and NOW only; written as
`a*TIME + b*NOW + c <= 0` (an equality is two such rows; a strict `<`, `!=` or a disjunction is refused):

  - a < 0 (a lower bound on the time, `TIME >= r*NOW + l`) needs b >= 0: the bound rises with now;
  - a = 0 (a test of now alone) needs b >= 0: `now <= q`;
  - a > 0 (an upper bound, `TIME <= s*NOW + u`) either has b >= 0 (the bound falls with now), or rises
    no faster than every lower bound of the edge, `TIME >= NOW` included (s <= r): `time = now + 45`.

Then, for now1 <= now2 and a time T2 the edge allows at now2, the least time the edge allows at now1,
T1 = max of its lower bounds at now1, exists and T1 <= T2: every lower bound is no higher at now1, so
T1 <= T2 <= each falling upper bound at now2 <= at now1; a rising upper bound u_j and a lower bound l_i
differ at now1 by (l_i - u_j)(now2) - (r_i - s_j)(now2 - now1) <= 0; `now <= q` holds at now1 too.
Along any execution, taking every edge at the least time its rows allow given the last action's time
(times never decrease: TIME >= NOW on every action) is therefore an execution too (induction over its
edges; action-free edges do not change now and their tests only hold more at an earlier now), with
the same edges, hence the same actions, fluents and once-groups, and every time no later. Registers
are read by no row, so they do not matter; fluent literals are decided by the fluents made. So:

  - the makespan (the last action's time, `now` at the final state) and `none` lose nothing when each
    edge is taken at its least time;
  - a label (state, fluents true, once-groups taken, time, actions) dominates another at the same
    (state, fluents, groups) whose time and actions (with a horizon) are no smaller: each way on from
    the other is a way on from it, as early or earlier, with no more actions.

The search: depth first from the root, moves earliest first (the first path found is the as-soon-as-
possible schedule of the nearest-in-time choices), a memo of the labels reached per (state, fluents,
groups), and a branch and bound for the makespan. A label is cut only by exact arguments: dominance; a
fluent that every way on tests true (start.required), false now, with no maker, or none whose rows leave
a time at now or later (by the lemma above a maker without a time at now has none at a later now: its
latest now, `_Edge.latest_now`, is exact; times never decrease); a lower bound (now, and for each such
fluent its makers' earliest time, their lower bounds at the start) no better than the best path found.
Times are scaled by their common denominator to whole numbers (ints compare and add faster than
Fractions, and as exactly). When the search ends within its budget, its best path is optimal over every
path of the automaton within the horizon, and no path means no execution within it.

Had a row been read looser than the semantics has it, the search would be a relaxation: its
`infeasible` would still hold, and its `optimal` is taken (pipeline._Run.proven_answer) only once the
reference semantics re-times its path to the search's value, which a relaxation's optimum then is the
program's. Only a cut of a real execution could give a wrong answer, and every cut above is proven
from the edges' own rows. docs/encoding.md section 5 has the argument in full.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from fractions import Fraction

from tgolc.compiler.backends.milp.arcform import _initially
from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.errors import TimeLimitReached
from tgolc.compiler.semantics.automaton import NOW, TIME, ActEdge, RAnd, RLin, RLit, ROr

LABELS = 500_000  # label expansions before the search gives up (counted: the same answer at any load; its memo
# holds at most as many labels, about 100 MB)
TIME_SHARE = 0.5  # of what is left of --time-limit, at most, for the search (the MILP gets the rest)
CHECK_EVERY = 256  # label expansions between readings of the deadline
OBJECTIVES = ("makespan", "none")
PHASE = "searching the arc model exactly"  # what the time limit interrupts, in its message


class Refused(Exception):
    """The program or objective is outside what the search proves (the message says why)."""


@dataclass
class Outcome:
    """What the search found: `proven` (the path is optimal, or no path exists within the horizon) or a
    budget ran out (`path`: the best found, or None; `why_stopped`: `labels`, `time` (its share of the
    time limit: the MILP gets the rest) or `deadline` (the time limit itself: the path is the answer));
    `value`: the path's makespan (exact)."""

    proven: bool
    path: list | None
    final: int | None
    value: Fraction | None
    labels: int
    why_stopped: str = ""


def _exact(x) -> Fraction | int:
    """An int for a whole number (int and Fraction compare and add exactly; ints are faster)."""
    if type(x) is int:
        return x
    if type(x) is not Fraction:
        x = Fraction(x)
    return x.numerator if x.denominator == 1 else x


def _quotient(x, y) -> Fraction | int:
    """x / y exactly (ints when it is whole)."""
    if y == 1:
        return x
    if y == -1:
        return -x
    return _exact(Fraction(x) / y)


@dataclass(slots=True)
class _Edge:
    """An edge's rows as bounds on its time given now: TIME >= r*now + l for (r, l) in lower, TIME <= s*now + u
    for (s, u) in upper, now <= q for q in tests (`never`: a row that never holds); its literals, effects and
    once-group as bit masks; `last_now`: the latest now at which the rows leave a time (None: no latest)."""

    act: bool
    lower: list = field(default_factory=list)
    upper: list = field(default_factory=list)
    tests: list = field(default_factory=list)
    never: bool = False
    positive: int = 0
    negative: int = 0
    adds: int = 0
    dels: int = 0
    group: int = 0  # the once-group's bit, 0 for none
    actions: int = 0
    last_now: object = None

    def least(self, now):
        """The least time the rows allow at `now` (None: none)."""
        t = now
        for r, c in self.lower:
            v = r * now + c
            if v > t:
                t = v
        for s, u in self.upper:
            if t > s * now + u:
                return None
        return t

    def earliest(self, start):
        """A lower bound on its time in any execution (lower bounds rise with now, now >= start)."""
        t = start
        for r, c in self.lower:
            t = max(t, r * start + c)
        return t

    def latest_now(self):
        """The latest now at which some time satisfies the rows (None: no latest): the rows leave a time at
        now iff every lower bound is below every upper bound and the tests hold; with the slopes refusal
        admits (s <= r), l_i(now) <= u_j(now) is (r - s) now <= u - l, a latest now when r > s, else always or
        never. By the lemma of the module docstring the set of such nows is closed downwards."""
        ends = list(self.tests)
        for r, c in self.lower:
            for s, u in self.upper:
                if r > s:
                    ends.append(_quotient(u - c, r - s))
                elif u < c:
                    self.never = True
        return min(ends) if ends else None

    def scaled(self, d: int) -> None:
        """Times multiplied by d (slopes unchanged): whole numbers where d is their common denominator."""
        self.lower = [(r, _exact(c * d)) for r, c in self.lower]
        self.upper = [(s, _exact(u * d)) for s, u in self.upper]
        self.tests = [_exact(q * d) for q in self.tests]

    def numbers(self) -> list:
        """The constants of its bounds and tests (their denominators set the search's scale)."""
        return [*(c for _, c in self.lower), *(u for _, u in self.upper), *self.tests]


def refusal(form, objective, max_actions: int | None = None) -> str | None:
    """None when the search proves its answers for this program and objective (`form`: its arcform.ArcForm),
    else why not."""
    try:
        LabelSearch(form, objective, max_actions)
    except Refused as e:
        return str(e)
    return None


class LabelSearch:
    """The search over one arc form's automaton (module docstring); raises Refused. `form`: an
    arcform.ArcForm (an ArcEncoder is one), whose analysis and slack registers the rows are read with."""

    def __init__(self, form, objective, max_actions: int | None = None, deadline: Deadline = NO_DEADLINE):
        from tgolc.compiler.backends.milp.start import required

        kind = str(objective[0])
        if kind not in OBJECTIVES:
            raise Refused(f"the objective {kind} is not one the exact search proves (only makespan and none)")
        self.makespan = kind == "makespan"
        self.form, self.aut, self.max_actions, self.deadline = form, form.aut, max_actions, deadline
        nodes = self.aut.nodes
        edges = [e for n in nodes for e in (*n.eps, *n.acts)]
        self._chains: dict = {}  # _values, per distinct chain
        parts = {e.eid: _guard_parts(e.guard, e) for e in edges}  # raises Refused before any search
        self.edges = {e.eid: self._rows(e, parts[e.eid][0]) for e in edges}  # ... as does this
        start = _exact(self.aut.model.start)
        self.scale = math.lcm(_denominator(start), *(x.denominator for c in self.edges.values() for x in c.numbers()
                                                     if type(x) is not int))
        for c in self.edges.values():  # whole numbers: ints add and compare faster than Fractions
            if self.scale != 1:
                c.scaled(self.scale)
            if c.act:
                c.last_now = c.latest_now()
        self.start = _exact(start * self.scale)
        out: dict[int, list] = {}
        for e in edges:
            out.setdefault(e.src, []).append(e)
        literals = {eid: lits for eid, (_, lits) in parts.items()}
        initially = {g: _initially(self.aut, g) for lits in literals.values() for _, g in lits}
        earliest = self._fluent_bits(edges, literals, initially)
        bit = self.bit  # start.required over bit masks: the fluents every way on tests true, per state
        positive = {eid: _union(bit[g] for lit, g in lits if lit.positive and not initially[g]) for eid, lits in literals.items()}
        self.required = required(nodes, out, positive, 0)
        self.need = {n: need for n, need in self.required.items() if need}
        self.bound_order = {n: sorted(((b, earliest[b]) for b in _bits(need) if b in earliest), key=lambda x: -x[1])
                            for n, need in self.need.items()}
        for e in edges:
            self._masks(e, self.edges[e.eid], literals[e.eid])
        self.final = [n.final for n in nodes]
        self.succ = {s: [(e, self.edges[e.eid], e.dst) for e in es
                         if self.required.get(e.dst) is not None and not self.edges[e.eid].never]
                     for s, es in out.items()}

    # ------------------------------------------------------------------ the rows, compiled (or refused)
    def _rows(self, e, rows: list) -> _Edge:
        """The edge's rows (its guard's, `rows`) over TIME and NOW, in exact numbers: its chain's bindings
        (each over the symbols where the chain starts, as ArcEncoder.bindings), then its slack register
        solved from the time equation (`_slack`), put in; without a slack, `time = e.time` is a row too."""
        act = isinstance(e, ActEdge)
        c = _Edge(act)
        values, rates, time_row = self._values(e) if act else ({}, _NOW_RATES, None)
        solved = [time_row] if time_row is not None else []
        allowed = (NOW, TIME) if act else (NOW,)
        for lin, op in rows:
            found = _at_rates(lin, rates)
            solved.append((*found, op) if found is not None else (*_substituted(lin, values), op))
        for row in solved:
            if len(row) == 4:  # over TIME and NOW already (_at_rates)
                a, b, const, op = row
            else:
                terms, const, op = row
                extra = [s for s in terms if s not in allowed]
                if extra:
                    raise Refused(f"a row of edge {_shown(e)} reads {', '.join(sorted(map(str, extra)))} (after its "
                                  "substitutions): the search takes edges at their least time and keeps no register")
                a, b = terms.get(TIME, 0), terms.get(NOW, 0)
            self._row(c, e, a, b, const)
            if op == "=":
                self._row(c, e, -a, -b, -const)
        if act:
            c.lower.append((1, 0))  # TIME >= NOW: action times never decrease
            least = min(r for r, _ in c.lower)
            for s, _ in c.upper:
                if s > least:
                    raise Refused(f"edge {_shown(e)}'s latest time rises with now faster than its earliest time "
                                  "(a no-wait equality `time = now + d` with a window): an earlier label may be unable "
                                  "to take it")
            c.actions = len(e.actions)
        c.lower = _strongest(c.lower, max)
        c.upper = _strongest(c.upper, min)
        return c

    def _values(self, e: ActEdge) -> tuple[dict, dict, tuple | None]:
        """What the action edge's rows are read with: the values of its chain's copies and of its slack
        (symbol -> (terms, constant)), those values over TIME and NOW as `_rates`, and the row `time = e.time`
        when there is no slack (else None). Once per distinct chain: the TSPTW program's 1,640 edges at
        n40 have 89 (one per distance), and everything here depends only on the key's parts."""
        nodes = self.aut.nodes
        key = (e.binds, e.time, e.outs, self.form.fresh_on_entry(e.src), nodes[e.src].registers, nodes[e.dst].registers)
        found = self._chains.get(key)
        if found is not None:
            return found
        values: dict = {}
        for r, v in e.binds:
            values[r] = _substituted(v, values)
        time = _substituted(e.time, values)
        slack = self._slack(e, time, values)
        time_row = None
        if slack is None:  # with a slack, time = e.time is what defines it (ArcEncoder.slack)
            terms = dict(time[0])
            terms[TIME] = terms.get(TIME, 0) - 1
            time_row = ({s: k for s, k in terms.items() if k != 0}, time[1], "=")
        else:
            r, value = slack
            values = {s: _put(*v, {r: value}) for s, v in values.items()}
            values[r] = value
        found = self._chains[key] = (values, _rates(values, (NOW, TIME)), time_row)
        return found

    def _slack(self, e, time: tuple, values: dict) -> tuple | None:
        """The edge's slack register and its value (terms, constant) over TIME and the symbols where the chain
        starts, solved from `TIME = time` (time: e.time with the bindings put in); None: no slack. The
        register is ArcForm.slack_register's, else one the chain chooses itself (a `pi` inside the chain:
        in scope neither at its source nor bound by the chain) that no register of the destination reads."""
        terms, const = time
        registers = self.aut.nodes[e.dst].registers
        kept_values: list = []

        def kept() -> list:
            if not kept_values:
                kept_values.append([_substituted(v, values)[0] for r, v in e.outs if r in registers])
            return kept_values[0]
        chosen = self.form.slack_register(e, terms, kept)
        if chosen is None:
            scope = set(self.aut.nodes[e.src].registers)
            chosen = next(((r, k) for r, k in terms.items() if r is not NOW and r is not TIME and r not in scope
                           and not any(r in v for v in kept())), None)
        if chosen is None:
            return None
        r, k = chosen  # r = (TIME - the rest of the time) / k
        value = {TIME: _quotient(1, k)}
        for s, x in terms.items():
            if s is not r:
                value[s] = value.get(s, 0) - _quotient(x, k)
        return r, ({s: x for s, x in value.items() if x != 0}, _quotient(-const, k))

    @staticmethod
    def _row(c: _Edge, e, a, b, k) -> None:
        """a*TIME + b*NOW + k <= 0 into c's bounds, or Refused."""
        if a < 0:
            if b < 0:
                raise Refused(f"edge {_shown(e)}'s earliest time falls as now grows")
            c.lower.append((_quotient(b, -a), _quotient(k, -a)))
        elif a > 0:
            c.upper.append((_quotient(-b, a), _quotient(-k, a)))
        elif b > 0:
            c.tests.append(_quotient(-k, b))
        elif b < 0:
            raise Refused(f"edge {_shown(e)} tests `now >= c`, which a later label passes and an earlier one may not")
        elif k > 0:
            c.never = True

    def _fluent_bits(self, edges: list, literals: dict, initially: dict) -> dict:
        """A bit per fluent a guard tests, in the order of their makers' latest now (the dead test reads the
        lowest bit not made: `_dead`), and what the dead test reads per fluent; returns the lower bound's
        (bit -> its makers' earliest time)."""
        tested = {g: None for lits in literals.values() for _, g in lits}
        last: dict[tuple, object] = {}  # fluent -> the latest now of a maker ("any": no latest)
        earliest: dict[tuple, object] = {}
        for e in edges:
            c = self.edges[e.eid]
            if not c.act or c.never:
                continue
            for g in (e.effects or self.aut.effects[e.action]).adds:
                if g in tested:
                    n = last.get(g)
                    last[g] = "any" if c.last_now is None or n == "any" else c.last_now if n is None else max(n, c.last_now)
                    s = c.earliest(self.start)
                    earliest[g] = s if g not in earliest else min(earliest[g], s)
        bounded = sorted((g for g in tested if last.get(g) not in (None, "any")), key=lambda g: last[g])
        order = [g for g in tested if g not in last] + bounded + [g for g in tested if last.get(g) == "any"]
        self.bit = {g: 1 << i for i, g in enumerate(order)}
        self.initial = sum(self.bit[g] for g in order if initially[g])
        self.no_maker = sum(self.bit[g] for g in order if g not in last)
        self.bounded = sum(self.bit[g] for g in bounded)
        self.last_now = {self.bit[g].bit_length() - 1: last[g] for g in bounded}
        return {self.bit[g]: t for g, t in earliest.items()}

    def _masks(self, e, c: _Edge, literals: list) -> None:
        for lit, g in literals:
            if lit.positive:
                c.positive |= self.bit[g]
            else:
                c.negative |= self.bit[g]
        if c.act:
            eff = e.effects or self.aut.effects[e.action]
            c.adds = sum(self.bit[g] for g in set(eff.adds) if g in self.bit)
            c.dels = sum(self.bit[g] for g in set(eff.dels) if g in self.bit)
            grp = self.form.a.group_of.get(e.eid)
            c.group = 0 if grp is None else 1 << grp

    # ------------------------------------------------------------------ the search
    def _dead(self, state: int, now, made: int) -> bool:
        """Can no way on from the label be an execution? Some fluent every way on tests true (start.required),
        false now, has no maker, or none that leaves a time at `now` or later (times never decrease; a maker
        without a time at now has none at a later now: `_Edge.latest_now`)."""
        if self.required.get(state) is None:
            return True
        unmade = self.need.get(state, 0) & ~made
        if not unmade:
            return False
        if unmade & self.no_maker:
            return True
        first = unmade & self.bounded
        return bool(first) and self.last_now[(first & -first).bit_length() - 1] < now

    def _least_end(self, state: int, now, made: int):
        for bit, earliest in self.bound_order.get(state, ()):
            if not made & bit:
                return max(now, earliest)
        return now

    def _moves(self, state: int, now, made: int, taken: int, count: int) -> list:
        """(time, 0, k, edges, final state, ...) for every final state reachable from `state` through
        action-free edges, and (time, 1, k, edges, destination, made, taken, count) for every action edge so
        reachable that can be taken (at its least time) without a dead end (`_dead`) or passing the
        horizon; earliest first, a final state before an action at the same time (k: the order found)."""
        found, stack = [], [(state, (), (state,))]
        final, succ, most = self.final, self.succ, self.max_actions
        while stack:
            s, path, seen = stack.pop()
            if final[s]:
                found.append((now, 0, len(found), path, s))
            for e, c, dst in succ.get(s, ()):
                if dst in seen or c.positive & ~made or c.negative & made or c.group & taken:
                    continue
                if c.tests and any(now > q for q in c.tests):
                    continue
                if not c.act:
                    stack.append((dst, (*path, e), (*seen, dst)))
                    continue
                t = c.least(now)
                if t is None or (most is not None and count + c.actions > most):
                    continue
                n_made = (made & ~c.dels) | c.adds
                if not self._dead(dst, t, n_made):
                    found.append((t, 1, len(found), (*path, e), dst, n_made, taken | c.group, count + c.actions))
        found.sort()
        return found

    def _dominated(self, memo: dict, key, t, count: int) -> bool:
        """Is a label at `key` with time t and `count` actions dominated by one reached before? If not, it
        is recorded (and those it dominates dropped)."""
        if self.max_actions is None:
            before = memo.get(key)
            if before is not None and before <= t:
                return True
            memo[key] = t
            return False
        labels = memo.setdefault(key, [])
        if any(t0 <= t and c0 <= count for t0, c0 in labels):
            return True
        labels[:] = [(t0, c0) for t0, c0 in labels if not (t <= t0 and count <= c0)] + [(t, count)]
        return False

    def run(self, labels: int | None = None, seconds: float | None = None) -> Outcome:
        """The search from the root, at most `labels` label expansions (LABELS) and `seconds` wall-clock seconds.
        The time limit (`deadline`) running out ends it with its best path (`deadline`), or, with none yet,
        raises TimeLimitReached."""
        labels = LABELS if labels is None else labels
        stop = _time.monotonic() + seconds if seconds is not None else None
        memo: dict = {}
        best: list = []  # [value, edges, final state]
        trail: list = []
        expanded = 0
        # a frame: [its moves, the next one's index, the trail's length at the frame]
        frames = [[self._moves(self.aut.root, self.start, self.initial, 0, 0), 0, 0]]
        while frames:
            frame = frames[-1]
            moves, i, depth = frame
            if i >= len(moves):
                frames.pop()
                continue
            frame[1] = i + 1
            move = moves[i]
            t, path = move[0], move[3]
            del trail[depth:]
            if best and self.makespan and t >= best[0]:  # earliest first: no later move ends earlier
                frame[1] = len(moves)
                continue
            if not move[1]:  # a final state at now: no way on from here ends earlier
                best[:] = [t, [*trail, *path], move[4]]
                if not self.makespan:
                    break
                frame[1] = len(moves)
                continue
            _, _, _, _, dst, made, taken, count = move
            if best and self._least_end(dst, t, made) >= best[0]:
                continue
            if self._dominated(memo, (dst, made, taken), t, count):
                continue
            expanded += 1
            if expanded % CHECK_EVERY == 0:
                try:
                    self.deadline.check(PHASE)
                except TimeLimitReached:
                    if not best:
                        raise
                    return self._outcome(False, best, expanded, "deadline")  # the path still answers (`feasible`)
                if stop is not None and _time.monotonic() > stop:
                    return self._outcome(False, best, expanded, "time")
            if expanded > labels:
                return self._outcome(False, best, expanded, "labels")
            trail.extend(path)
            frames.append([self._moves(dst, t, made, taken, count), 0, len(trail)])
        return self._outcome(True, best, expanded)

    def _outcome(self, proven: bool, best: list, expanded: int, why: str = "") -> Outcome:
        if not best:
            return Outcome(proven, None, None, None, expanded, why)
        return Outcome(proven, best[1], best[2], Fraction(best[0]) / self.scale, expanded, why)


def _union(bits) -> int:
    mask = 0
    for b in bits:
        mask |= b
    return mask


def _bits(mask: int):
    """The set bits of a mask, lowest first."""
    while mask:
        low = mask & -mask
        yield low
        mask ^= low


def _strongest(bounds: list, pick) -> list:
    """Of bounds with one slope only the strongest constant matters (max for lower bounds, min for upper)."""
    by_slope: dict = {}
    for r, c in bounds:
        by_slope[r] = c if r not in by_slope else pick(by_slope[r], c)
    return list(by_slope.items())


def _denominator(x) -> int:
    return x.denominator  # an int's is 1


def _substituted(lin, values: dict) -> tuple[dict, object]:
    """lin with `values` (symbol -> (terms, constant)) put in: (terms, constant), exact, no zero term."""
    return _put(lin.coeffs, lin.const, values)


def _rates(values: dict, allowed: tuple) -> dict:
    """Each symbol with a value over `allowed` (TIME, NOW) only, and those symbols themselves, as
    (TIME's coefficient, NOW's, constant): a row over them is then three sums (_at_rates), with no terms
    built. An edge's rows are mostly over its own symbols (`w`, the chain's copy of `t`), whose values
    every row of the edge shares."""
    rates = {NOW: (0, 1, 0)}
    if TIME in allowed:
        rates[TIME] = (1, 0, 0)
    for sym, (terms, const) in values.items():
        if all(s in allowed for s in terms):
            rates[sym] = (terms.get(TIME, 0), terms.get(NOW, 0), const)
    return rates


_NOW_RATES = {NOW: (0, 1, 0)}  # an action-free edge's rows: over now alone


def _at_rates(lin, rates: dict) -> tuple | None:
    """(a, b, k) of lin = a*TIME + b*NOW + k, exact, when every symbol of lin has rates; else None (then
    the general substitution, _substituted, says what the row reads)."""
    a = b = 0
    k = _exact(lin.const)
    for sym, c in lin.coeffs.items():
        found = rates.get(sym)
        if found is None:
            return None
        c = _exact(c)
        ta, tb, tk = found
        if ta:
            a += c * ta
        if tb:
            b += c * tb
        if tk:
            k += c * tk
    return a, b, k


def _put(coeffs: dict, const, values: dict) -> tuple[dict, object]:
    """sum(c * symbol) + const with `values` (symbol -> (terms, constant)) put in, exact, no zero term:
    one pass over the terms, in plain ints where the numbers are whole."""
    terms: dict = {}
    const = _exact(const)
    for sym, c in coeffs.items():
        c = _exact(c)
        found = values.get(sym)
        if found is None:
            terms[sym] = terms.get(sym, 0) + c
            continue
        if found[1]:
            const += c * found[1]
        for s, k in found[0].items():
            terms[s] = terms.get(s, 0) + c * k
    return {s: k for s, k in terms.items() if k != 0}, const


def _guard_parts(guard, e, rows: list | None = None, literals: list | None = None) -> tuple[list, list]:
    """The guard's linear rows (lin, op) with op `<=` or `=`, and its fluent literals as (literal, fluent),
    in one walk; Refused for a strict `<`, `!=` or a disjunction."""
    rows = [] if rows is None else rows
    literals = [] if literals is None else literals
    match guard:
        case RLin(lin=lin, op=op):
            if op not in ("<=", "="):
                raise Refused(f"edge {_shown(e)}'s guard has `{op}`, which the search does not take at a least time")
            rows.append((lin, op))
        case RLit():
            literals.append((guard, (guard.fluent, guard.key)))
        case RAnd(args=args):
            for a in args:
                if type(a) is RLin and a.op == "<=":  # the common conjuncts without a call each
                    rows.append((a.lin, "<="))
                elif type(a) is RLit:
                    literals.append((a, (a.fluent, a.key)))
                else:
                    _guard_parts(a, e, rows, literals)
        case ROr(args=args):
            if args:
                raise Refused(f"edge {_shown(e)}'s guard has a disjunction: a choice of its own")
            rows.append((_const(1), "<="))  # FALSE: 1 <= 0
    return rows, literals


def _const(k: int):
    from tgolc.compiler.semantics.linear import Lin
    return Lin.num(k)


def _shown(e) -> str:
    where = f" at {e.span}" if getattr(e, "span", None) is not None else ""
    return (";".join(map(str, e.actions)) if isinstance(e, ActEdge) else "(test)") + where


def search(form, objective, max_actions: int | None, deadline: Deadline = NO_DEADLINE,
           labels: int | None = None) -> Outcome | str:
    """The search's outcome, or why it does not apply (a string); at most `labels` label expansions and
    TIME_SHARE of what is left of the deadline."""
    try:
        s = LabelSearch(form, objective, max_actions, deadline)
    except Refused as e:
        return str(e)
    left = deadline.left()
    return s.run(labels, None if left is None else max(0.0, left) * TIME_SHARE)
