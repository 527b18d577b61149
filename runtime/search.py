"""Depth-first search over the transitions of `runtime.semantics`, as the paper's Prolog does it.

An explicit stack of choice points (no Python recursion, so long executions do not overflow); each
choice point remembers the constraint store's level, which is restored when the search backtracks.
A configuration whose whole subtree was explored without an execution is remembered by its key
(`Semantics.config_key`: only where no unknown time or value is involved), and an equal one met
later (the same actions in another interleaving, say) is not explored again: its subtree is the
same, so neither the executions found, their order, nor the deepest failure change.
"""
from __future__ import annotations

import time
from bisect import bisect_left
from collections.abc import Iterator

from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.automaton import pi_site
from tgolc.runtime.semantics import Config, Semantics, Situation, TimeUp, initial_situation


def explore(sem: Semantics, deadline: float | None = None, record: list[int] | None = None,
            follow: tuple[int, ...] | None = None, hints: Hints | None = None) -> Iterator[Situation]:
    """Every final situation of the main program, in search order. The store holds the path's
    constraints while the consumer looks at a yielded situation.

    A derivation is the path to a final situation: at each depth, which alternative of the
    transitions there was taken (0 = the first). `record`: set to the derivation of each situation
    as it is yielded; `follow`: only that derivation is tried (nothing is yielded if it fails here).
    `hints` (Hints): only the alternatives that bind pi and test variables to the hinted objects are
    tried (a restriction of the search: what it yields are executions). A derivation recorded under
    hints is followed under the same hints."""
    store = sem.store
    sem.deadline = deadline
    root = Config((sem.model.main, None), {}, initial_situation(sem.model))
    # each choice point: its alternatives, the store's level, its configuration's key, executions found before it
    stack = [(_frame(iter([(root, (), None)]), 0, follow), store.level, None, 0)]
    failed: set = set()  # keys of configurations explored without an execution
    found = 0
    while stack:
        it, level, key, found_before = stack[-1]
        store.pop_to(level)  # before the generator goes on: it may consult the store (checks, concurrent branches)
        nxt = next(it, None)
        if nxt is None:
            stack.pop()
            if key is not None and found == found_before:
                failed.add(key)
            continue
        cfg, cs, why = nxt
        if not store.push(cs):
            if why is not None:
                sem.fail(cfg.sit if why.kind != "constraint" or cfg.sit.parent is None else cfg.sit.parent, why)
            continue
        if deadline is not None and time.monotonic() > deadline:
            raise TimeUp()
        if cfg.stack is None and sem.exogenous_next(cfg.sit) is not None:  # the program is done, the world is not
            stack.append((_frame(sem.successors(cfg), len(stack), follow), store.level, None, found))
            continue
        if cfg.stack is None:
            if sem.trace is not None and cfg.sit.length < len(sem.trace):
                name, args, t = sem.trace[cfg.sit.length]
                sem.fail(cfg.sit, _finished_early(name, args, t))
                continue
            found += 1
            if record is not None:
                record[:] = [frame.taken for frame, *_ in stack]
            yield cfg.sit
            continue
        if hints is not None:  # a restricted search: no configuration is remembered as failed
            frame = hints.frame(sem.successors(cfg), cfg)
            stack.append((frame if follow is None else _Along(frame, _at(follow, len(stack))), store.level, None, found))
            continue
        key = sem.config_key(cfg)
        if key is not None and key in failed:
            continue
        stack.append((_frame(sem.successors(cfg), len(stack), follow), store.level, key, found))
    store.pop_to(0)


class _Counted:
    """A frame's alternatives, counting those taken (`taken`: the index of the last one)."""

    __slots__ = ("it", "taken")

    def __init__(self, it: Iterator) -> None:
        self.it, self.taken = it, -1

    def __iter__(self) -> _Counted:
        return self

    def __next__(self):
        item = next(self.it)
        self.taken += 1
        return item


class _Only(_Counted):
    """Only alternative `index` of a frame (the ones before it are generated and passed over)."""

    __slots__ = ("index",)

    def __init__(self, it: Iterator, index: int) -> None:
        super().__init__(it)
        self.index = index

    def __next__(self):
        while self.taken < self.index:
            item = next(self.it)
            self.taken += 1
            if self.taken == self.index:
                return item
        raise StopIteration


class _Hinted(_Counted):
    """Only the alternatives that bind no variable to an object other than the hinted one (the others
    are generated, counted and passed over, so the recorded indices are those of the whole search)."""

    __slots__ = ("base", "hints", "length")

    def __init__(self, it: Iterator, base: dict, hints: Hints, length: int) -> None:
        super().__init__(it)
        self.base, self.hints, self.length = base, hints, length

    def __next__(self):
        while True:
            item = next(self.it)
            self.taken += 1
            env, base = item[0].env, self.base
            if env is base or all(base.get(v) is x or self.hints.agrees(v, x, self.length) for v, x in env.items()):
                return item


class _Prebound(_Hinted):
    """A `pi`'s hinted alternatives with its test-bound variables bound to the hinted objects beforehand,
    so that the test binding them matches those objects only (as if its other answers were passed over)."""

    __slots__ = ("bind",)

    def __init__(self, it: Iterator, base: dict, hints: Hints, length: int, bind: dict) -> None:
        super().__init__(it, base, hints, length)
        self.bind = bind

    def __next__(self):
        cfg, cs, why = super().__next__()
        return Config(cfg.stack, {**cfg.env, **self.bind}, cfg.sit, cfg.unfold), cs, why


class Hints:
    """The objects a compiler's answer binds the pi and test variables to: per action of the sequence,
    the (pi_site(variable), object text) pairs in scope where it is performed (automaton.Decoded.scopes).
    A variable bound after k actions agrees with the hints when it takes the object it has at the first
    action from the k-th on where it is in scope, or when no such action names it."""

    def __init__(self, scopes, model: ir.Model) -> None:
        self.at: dict[tuple, list[tuple[int, str]]] = {}
        for k, scope in enumerate(scopes):
            for site, obj in scope:
                self.at.setdefault(site, []).append((k, obj))
        self.objects = {str(o): o for o in model.objects}  # object text -> the model's object
        self.sites: dict = {}  # variable -> its entry of `at` (None: not hinted)

    def hinted(self, var, length: int) -> str | None:
        """The object the hints give the variable when it is bound after `length` actions (None: any)."""
        found = self.sites.get(var, False)
        if found is False:
            found = self.sites[var] = self.at.get(pi_site(var)) if isinstance(var, ir.Var) else None
        if not found:
            return None
        k = bisect_left(found, (length, ""))
        return found[k][1] if k < len(found) else None

    def agrees(self, var, value, length: int) -> bool:
        if not isinstance(value, ir.Obj):
            return True
        obj = self.hinted(var, length)
        return obj is None or obj == str(value)

    def frame(self, it: Iterator, cfg: Config) -> _Counted:
        """The frame of cfg's alternatives under the hints."""
        prog, length = cfg.stack[0], cfg.sit.length
        if type(prog) is ir.Pi:
            bind = {v: self.objects[obj] for v in prog.vars if v.role == "bound"
                    and (obj := self.hinted(v, length)) is not None and obj in self.objects}
            if bind:
                return _Prebound(it, cfg.env, self, length, bind)
        return _Hinted(it, cfg.env, self, length)


class _Along(_Counted):
    """Only alternative `index` of a hinted frame, by the frame's own count (as `record` saw it)."""

    __slots__ = ("index",)

    def __init__(self, frame: _Counted, index: int) -> None:
        super().__init__(frame)
        self.index = index

    def __next__(self):
        while self.it.taken < self.index:
            item = next(self.it)
            if self.it.taken == self.index:
                self.taken = self.index
                return item
        raise StopIteration


def _at(follow: tuple[int, ...], depth: int) -> int:
    return follow[depth] if depth < len(follow) else -1


def _frame(it: Iterator, depth: int, follow: tuple[int, ...] | None) -> _Counted:
    if follow is None:
        return _Counted(it)
    return _Only(it, _at(follow, depth))


def _finished_early(name, args, t):
    """`t` is None where the trace leaves times free (the monitor's can_do): then no time is shown; a
    numeric argument the trace leaves free (None: the re-timing of a compiler's answer) shows as `_`."""
    from tgolc.runtime.semantics import Why
    args = ["_" if a is None else a for a in args]
    parts = args if t is None else [*args, str(t)]
    shown = f"{name}({', '.join(parts)})" if parts else name
    return Why("finished-early", f"the program has finished, but the schedule goes on with {shown}", None)


__all__ = ["explore", "Hints", "TimeUp", "ir"]
