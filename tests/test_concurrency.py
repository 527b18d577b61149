"""ConGolog's concurrency (De Giacomo, Lesperance and Levesque, AIJ 2000) in the language, the
interpreter and the checker, on cases worked out by hand from its Trans and Final; and the
compiler's refusal. The corpus cases conc_interleave, pconc and interrupts (tests/cases) are run by
the interpreter's and the checker's corpus tests as well."""
from __future__ import annotations

import json

import pytest
from tgolc.compiler.api import load_model_text
from tgolc.compiler.errors import CompileError, ParseError
from tgolc.compiler.frontend import ast
from tgolc.compiler.frontend.parser import parse_string
from tgolc.compiler.frontend.printer import program_text
from tgolc.compiler.passes.ground import ground
from tgolc.runtime.checker import check_schedule
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.semantics import Limits

from tests.cases import BY_ID, CONCURRENT_CASES, from_schedule, to_schedule
from tests.support import run_cli

ACTIONS = "action a(t);\naction b(t);\naction c(t);\naction d(t);\n"


def _shape(p):
    match p:
        case ast.Call(name=n):
            return n
        case ast.Seq(items=items):
            return ("seq", *map(_shape, items))
        case ast.Choice(items=items):
            return ("choice", *map(_shape, items))
        case ast.Conc(items=items):
            return ("||", *map(_shape, items))
        case ast.PConc(items=items):
            return (">>", *map(_shape, items))
        case ast.ConcStar(body=b):
            return ("||*", _shape(b))
        case ast.Star(body=b):
            return ("*", _shape(b))
    raise AssertionError(p)


# ---------------------------------------------------------------------------------------------- syntax
@pytest.mark.parametrize("body, expected", [
    ("a; b || c", ("||", ("seq", "a", "b"), "c")),                    # ';' binds tighter than '||'
    ("a | b || c", ("||", ("choice", "a", "b"), "c")),                # '|' binds tighter than '||'
    ("a || b >> c", (">>", ("||", "a", "b"), "c")),                   # '||' binds tighter than '>>'
    ("a >> b >> c", (">>", "a", "b", "c")),
    ("a || { b >> c }", ("||", "a", (">>", "b", "c"))),
    ("a ||*; b", ("seq", ("||*", "a"), "b")),                          # '||*' takes one statement
    ("{ a; b } ||* || c*", ("||", ("||*", ("seq", "a", "b")), ("*", "c"))),
])
def test_precedence(body, expected):
    (main,) = [d for d in parse_string(ACTIONS + f"main {{ {body} }}") if isinstance(d, ast.MainDecl)]
    assert _shape(main.body) == expected


def test_interrupts_parse_and_print_back():
    text = (ACTIONS + "relation r(number);\nfluent f;\n"
            "main { prioritized_interrupts { <x : r(x) and x > 1 -> a(x); b(x)>; <f -> c(1) || d(2)>; } >> d(3) }\n")
    decls = parse_string(text)
    (main,) = [d for d in decls if isinstance(d, ast.MainDecl)]
    block = main.body.items[0]
    assert isinstance(block, ast.Interrupts) and [p.name for p in block.items[0].params] == ["x"]
    assert block.items[1].params == ()
    printed = program_text(decls)
    assert program_text(parse_string(printed)) == printed
    assert _strip(parse_string(printed)) == _strip(decls)


def _strip(decls):
    """The declarations without spans (the printer keeps everything else)."""
    from tgolc.compiler.frontend.printer import decl
    return [decl(d) for d in decls]


@pytest.mark.parametrize("body, message", [
    ("<f -> a(1)>", "an interrupt `<cond -> body>` stands only inside `prioritized_interrupts"),
    ("prioritized_interrupts { <f -> a(1) }", "unexpected '}'"),
    ("a(1) ||", "unexpected '}'"),
])
def test_misuse_is_a_parse_error_with_a_place(body, message):
    with pytest.raises(ParseError) as e:
        parse_string(ACTIONS + "fluent f;\n" + f"main {{ {body} }}\n")
    assert message in str(e.value)
    assert e.value.span is not None and e.value.span.line == 6


def test_missing_closing_angle_is_named():
    with pytest.raises(ParseError) as e:
        parse_string(ACTIONS + "fluent f;\nmain { prioritized_interrupts { <f -> a(1) } }\n")
    assert "expected '>'" in str(e.value)


def test_prioritized_interrupts_is_a_keyword():
    with pytest.raises(ParseError, match="keyword"):
        parse_string("action prioritized_interrupts(t);\n")


# ---------------------------------------------------------------------------------------------- interpreter
def _runs(text: str, horizon: int = 6):
    result = interpret(load_model_text(text), all=True, limits=Limits(max_steps=horizon))
    return result, [[(n, t) for n, _, t in from_schedule(e.schedule)] for e in result.executions]


def test_interleavings_in_congologs_order():
    # Trans of (a; b) || c: the left branch first (a, then b or c), then the right (c, then a; b)
    _, runs = _runs(ACTIONS + "main { { a(1); b(2) } || c(1) }")
    assert runs == [[("a", "1"), ("c", "1"), ("b", "2")], [("c", "1"), ("a", "1"), ("b", "2")]]


def test_conc_is_final_when_both_branches_are():
    # Final(nil || a*) holds at once; then each a is a step of the right branch before b
    result, runs = _runs(ACTIONS + "main { { nil || a(1)* }; b(2) }", horizon=3)
    assert runs == [[("b", "2")], [("a", "1"), ("b", "2")], [("a", "1"), ("a", "1"), ("b", "2")]]
    assert result.cut  # a* has more within a longer horizon


def test_a_branch_that_cannot_end_blocks_the_end():
    result, runs = _runs(ACTIONS + "main { a(1) || ?(false) }")
    assert runs == [] and result.status == "no-execution"


def test_low_priority_never_acts_while_the_high_one_can():
    text = ACTIONS + "main { { a(1); a(2); a(3) } OP pi t { b(t) } }"
    _, plain = _runs(text.replace("OP", "||"))
    assert len(plain) == 4  # b before, between and after the a's
    result, prioritised = _runs(text.replace("OP", ">>"))
    assert prioritised == [[("a", "1"), ("a", "2"), ("a", "3"), ("b", "3")]]
    assert result.status == "execution" and not result.cut


def test_the_low_branch_acts_when_the_high_one_cannot():
    _, runs = _runs(BY_ID["pconc"].program.read_text())
    assert runs == [[("b", "1"), ("a", "2"), ("a", "4"), ("c", "4")]]


def test_an_interrupt_fires_when_its_condition_holds():
    text = ("fluent alarm { initially false; true after ring(t); false after silence(t); }\n"
            "action ring(t); action silence(t); action work(t);\n"
            "main { ring(1); prioritized_interrupts { <alarm -> silence(2)>; } ; work(3) }")
    _, runs = _runs(text)
    assert runs == [[("ring", "1"), ("silence", "2"), ("work", "3")]]
    _, quiet = _runs(text.replace("ring(1); ", ""))  # the condition never holds: the interrupts stop at once
    assert quiet == [[("work", "3")]]


def test_concurrent_iteration():
    # a ||* may end at once, or start a copy of a (and may start another, ...)
    result, runs = _runs(ACTIONS + "main { a(1) ||*; b(2) }", horizon=3)
    assert runs == [[("b", "2")], [("a", "1"), ("b", "2")], [("a", "1"), ("a", "1"), ("b", "2")]]


def test_branches_keep_their_own_bindings():
    text = ("sort S = {s1, s2};\naction go(x: S, t);\n"
            "proc twice(x: S) go(x, 1); go(x, 2) endproc\n"
            "main { pi x: S { ?(x = s1); twice(x) } || pi x: S { ?(x = s2); twice(x) } }")
    result = interpret(load_model_text(text), all=True)
    runs = [[(a.args[0], str(a.time)) for a in e.schedule.actions] for e in result.executions]
    # each branch's x (and twice's x, called from both) stays its own; time never goes back
    assert runs == [[("s1", "1"), ("s2", "1"), ("s1", "2"), ("s2", "2")], [("s1", "1"), ("s2", "1"), ("s2", "2"), ("s1", "2")],
                    [("s2", "1"), ("s1", "1"), ("s1", "2"), ("s2", "2")], [("s2", "1"), ("s1", "1"), ("s2", "2"), ("s1", "2")]]
    assert result.status == "execution" and result.exhausted


def test_a_priority_that_depends_on_unknown_times_is_not_proven():
    # with s > 5 the high branch cannot act, c(7) may, and then d(8): an execution. The search takes
    # the high branch as able whenever its step is consistent (s <= 5), so it misses that execution;
    # its answer must then not be "no execution".
    text = (ACTIONS + "fluent cdone { true after c(t); }\n"
            "main { pi s { b(s); { a(5) | { ?(cdone); d(8) } } >> c(7); ?(s > 5) } }")
    result, runs = _runs(text)
    assert runs == [] and result.status == "unknown"
    schedule = to_schedule([("b", (), "6"), ("c", (), "7"), ("d", (), "8")])
    assert check_schedule(load_model_text(text), schedule).valid


COUNTERS = (ACTIONS + "fluent n: number { initially 0; = n + 1 after a(t); }\n"
            "fluent m: number { initially 0; = m + 1 after b(t); }\n")


# regression: each step of a `||*` copy nested a new frame inside the last one, so the search
# recursed once per copy started: `{a(now); b(now)} ||*` raised RecursionError after a few hundred
# steps in-process (and took time cubic in the steps, over 300 s for 400). The copies are now the
# threads of one frame. The other long runs (interleaved loops, priorities, interrupts, a while
# loop) must not nest either: each is run on Python's default recursion limit.
@pytest.mark.parametrize("body, actions", [
    ("{ a(now); b(now) } ||*; ?(n >= 300)", 600),
    ("{ a(now); ?(n >= 200); b(now) } ||*; ?(m >= 200)", 400),  # 200 copies running at once
    ("{ while n < 600 do a(now) endwhile } || { while m < 600 do b(now) endwhile }", 1200),
    ("{ while n < 600 do a(now) endwhile } >> { while m < 600 do b(now) endwhile }", 1200),
    ("prioritized_interrupts { <m < 600 and n > m -> b(now)>; <n < 600 -> a(now)>; }", 1200),
    ("while n < 1200 do a(now) endwhile", 1200),
])
def test_long_runs_do_not_nest_a_frame_per_step(body, actions):
    import sys
    model = load_model_text(COUNTERS + f"main {{ {body} }}")
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(1000)  # Python's default: the CLI's deep stack must not be what saves it
    try:
        result = interpret(model)
    finally:
        sys.setrecursionlimit(limit)
    assert result.status == "execution" and len(result.executions[0].actions) == actions


# regression: a procedure that recurses through `||` nested a frame per call, and raised
# RecursionError after a couple of hundred calls; a branch that is a running `||` with nothing
# after it is now spliced into the frame around it (the same steps in the same order)
@pytest.mark.parametrize("body", ["b(now) || p", "p || b(now)"])
def test_a_procedure_recursing_through_interleaving_does_not_nest(body):
    import sys
    model = load_model_text(COUNTERS + f"proc p a(now); if n < 250 then {{ {body} }} endif endproc\nmain {{ p }}")
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(1000)
    try:
        result = interpret(model)
    finally:
        sys.setrecursionlimit(limit)
    assert result.status == "execution" and len(result.executions[0].actions) == 499
    small = load_model_text(COUNTERS + f"proc p a(now); if n < 3 then {{ {body} }} endif endproc\nmain {{ p }}")
    orders = [[a.name for a in e.actions] for e in interpret(small, all=True).executions]
    assert len(orders) == len({tuple(o) for o in orders}) and all(o.count("a") == 3 and o.count("b") == 2 for o in orders)


# regression: with no execution within --max-steps, the search went through every interleaving of
# the copies' actions (exponentially many; `--max-steps 100` ran over 300 s). Configurations whose
# subtree had no execution are now remembered where no unknown is involved, and the many
# interleavings that reach the same copies and the same n are explored once: the number of moves
# grows with the square of the bound, and the answer is still the honest "cut, not proven"
def test_a_search_without_execution_does_not_revisit_interleavings():
    from tgolc.runtime.interpreter import executions

    model = load_model_text(COUNTERS + "main { { a(now); b(now) } ||*; ?(n >= 400) }")
    holder: list = []
    assert list(executions(model, Limits(max_steps=40), sem_out=holder)) == []
    sem = holder[0]
    assert sem.cut and sem.deepest.why.kind == "limit" and sem.deepest.depth == 40
    assert sem.moves_made < 10_000, sem.moves_made  # 2983 moves; every interleaving: well over a million
    result = interpret(model, limits=Limits(max_steps=40))
    assert result.status == "unknown" and result.cut and not result.timed_out


# regression: the time limit was looked at only between the search's choice points, so a thread's
# step that takes long to find (here: a million loop iterations without an action) ran past it
def test_the_time_limit_holds_inside_a_threads_step():
    model = load_model_text(COUNTERS + "main { { while true do ?(true) endwhile } || a(1) }")
    result = interpret(model, limits=Limits(max_unfold=10**6), time_limit=0.5)
    assert result.timed_out and result.status == "unknown" and not result.executions


# ---------------------------------------------------------------------------------------------- checker
def test_the_checker_judges_priority_without_the_schedule():
    # the schedule goes on with b, but the program can do a(2) there: b must wait, whatever comes next
    text = ACTIONS + "main { { a(1); a(2) } >> pi t { b(t) } }"
    bad = check_schedule(load_model_text(text), to_schedule([("a", (), "1"), ("b", (), "1"), ("a", (), "2")]))
    assert not bad.valid and (bad.kind, bad.index) == ("mismatch", 2)
    assert "it can do a(2)" in bad.reason
    good = check_schedule(load_model_text(text), to_schedule([("a", (), "1"), ("a", (), "2"), ("b", (), "7")]))
    assert good.valid, good.render()


def test_the_checker_accepts_every_interleaving_and_rejects_an_order_no_branch_has():
    text = ACTIONS + "main { { a(1); b(1) } || { c(1); d(1) } }"
    model = load_model_text(text)
    result = interpret(model, all=True)
    assert len(result.executions) == 6  # the orders of a b among c d
    for e in result.executions:
        assert check_schedule(model, e.schedule).valid
    bad = check_schedule(model, to_schedule([("a", (), "1"), ("d", (), "1"), ("c", (), "1"), ("b", (), "1")]))
    assert not bad.valid and (bad.kind, bad.index) == ("mismatch", 2)


# ---------------------------------------------------------------------------------------------- CLI and compiler
def test_interpret_all_lists_exactly_the_interleavings():
    run = run_cli("interpret", BY_ID["conc_interleave"].program, "--all", "--json")
    assert run.status == 0, run.err
    got = [[(s["name"], s["time"]) for s in json.loads(line)["actions"]] for line in run.out.splitlines()]
    assert got == [[("a", "1"), ("b", "3"), ("c", "3")], [("a", "1"), ("c", "2"), ("b", "3")],
                   [("c", "2"), ("a", "2"), ("b", "3")]]


# regression: --all listed one execution per derivation, so an action sequence came once per place a
# branch's test of `now` can take among the other branch's actions (examples/coffee_concurrent.gol:
# 1828 "executions" of 6 action sequences). Each sequence is now listed once, at its first
# derivation, with the best optimum over all of them: here a b is derived first with b's test after
# a (t <= 1: at best 1), then with the test before a (t <= 10: at best 10)
def test_interpret_all_lists_each_action_sequence_once_with_its_best_derivation():
    text = ACTIONS + "main { pi t { ?(t <= 10); a(t) } || { ?(now <= 1); b(now) } }\nmaximize now;\n"
    result = interpret(load_model_text(text), all=True)
    assert [[a.name for a in e.actions] for e in result.executions] == [["a", "b"], ["b", "a"]]
    assert [e.derivations for e in result.executions] == [2, 1] and result.derivations == 3
    assert [(e.best.bound, e.best.attained) for e in result.executions] == [(10, True), (10, True)]
    assert [e.schedule.objective[1] for e in result.executions] == [0, 0]  # chooseTimes' of the first derivation
    assert result.best()[0] == 1 and result.best()[1].bound == 10
    first = interpret(load_model_text(text))  # the first answer is the paper's, as before
    assert [(a.name, str(a.time)) for a in first.executions[0].schedule.actions] == [("a", "0"), ("b", "0")]


def test_interpret_all_says_how_many_derivations_it_merged(tmp_path):
    program = tmp_path / "twice.gol"
    program.write_text(ACTIONS + "main { pi t { ?(t <= 10); a(t) } || { ?(now <= 1); b(now) } }\nmaximize now;\n")
    run = run_cli("interpret", str(program), "--all")
    assert run.status == 0, run.err
    assert run.out.splitlines()[-2:] == ["best: maximize = 10 (execution 1)", "2 execution(s) (3 derivations)"]


# the compiler against the interpreter on hand-worked programs of each construct: (body, horizon, the
# least makespan over every execution the interpreter finds within the horizon, None: no execution)
COMPILED = [
    ("a(1) || b(2)", 2, 2),
    ("{ a(3); b(4) } || pi t { ?(t >= 1); c(t) }", 3, 4),
    ("{ a(1); b(2) } >> c(0)", 3, None),  # c only once a; b is done: at 2, too late for c(0)
    ("{ a(1); b(2) } >> pi t { c(t) }", 3, 2),
    ("pi t { ?(t >= 2); a(t) } >> b(1)", 2, None),  # a can always step (some t >= 2): b comes after a, too late
    ("pi t { ?(t >= 2); a(t) } >> pi t { b(t) }", 2, 2),
    ("{ a(1) ||* }; b(1)", 3, 1),
    ("prioritized_interrupts { <now < 2 -> a(now + 1)>; <true -> b(5)> }", 3, None),  # b forever
    ("prioritized_interrupts { <now < 2 -> a(now + 1)> }; c(now)", 3, 2),
    ("r || r", 4, 2),  # one call site twice at once: each copy has its own register for q's T
    ("{ pi x { ?(x >= 1); a(x) } } ||*; b(now + 1)", 3, 1),
]
PROCS = "proc q(T) a(T); b(T) endproc\nproc r q(now + 1) endproc\n"


@pytest.mark.parametrize("body, horizon, best", COMPILED)
def test_compile_concurrency_as_the_interpreter_runs_it(body, horizon, best):
    from tgolc.compiler.api import compile_model

    from tests.generators.oracle import best_value

    model = load_model_text(ACTIONS + PROCS + "proc p\n    " + body + "\nendproc\nmain { p }\n")
    truth = best_value(model, ("makespan", None), horizon)
    assert truth.complete
    assert (truth.value.value if truth.value else None) == best
    result = compile_model(model, horizon=horizon)
    if best is None:
        assert result.status == "infeasible", result.message
        return
    assert result.status == "optimal", result.message
    assert result.objective == best
    assert result.check is not None and result.check.valid


@pytest.mark.parametrize("body, message", [
    ("pi t { ?(t != 3); a(t) } >> b(1)", "a disjunction or `!=` over it"),
    ("{ a(1); b(1) } ||*", "runs more than 64 branches at once"),
])
def test_compile_refuses_what_it_cannot_encode_exactly(body, message, tmp_path):
    text = ACTIONS + "proc q(T) a(T); b(T) endproc\nproc r q(now + 1) endproc\nproc p\n    " + body + "\nendproc\nmain { p }\n"
    with pytest.raises(CompileError) as e:
        ground(load_model_text(text))
    assert message in e.value.message
    path = tmp_path / "conc.gol"
    path.write_text(text)
    run = run_cli("compile", path, "--horizon", "3")
    assert run.status == 2 and "Traceback" not in run.err and "conc.gol:" in run.err


COFFEE_CONCURRENT = [  # the first answer: alice's call between two trips, bob's after the last delivery
    ("pickupCoffee", (), "80"), ("startGo", ("cm", "office(joe)"), "80"), ("endGo", ("cm", "office(joe)"), "90"),
    ("giveCoffee", ("joe",), "90"), ("answer", ("alice",), "90"), ("startGo", ("office(joe)", "cm"), "90"),
    ("endGo", ("office(joe)", "cm"), "100"), ("pickupCoffee", (), "100"), ("startGo", ("cm", "office(bill)"), "100"),
    ("endGo", ("cm", "office(bill)"), "108"), ("giveCoffee", ("bill",), "108"), ("answer", ("bob",), "112"),
]


def test_the_concurrent_coffee_example():
    # regression: the search let a branch's generator go on with the constraints of the sibling
    # explored before it still in the store, and found no execution of this program at all
    from tgolc.compiler.api import load_model

    from tests.cases import EXAMPLES

    model = load_model(EXAMPLES / "coffee_concurrent.gol")
    result = interpret(model)
    assert [from_schedule(e.schedule) for e in result.executions] == [COFFEE_CONCURRENT]
    assert check_schedule(model, to_schedule(COFFEE_CONCURRENT)).valid
    late = check_schedule(model, to_schedule([*COFFEE_CONCURRENT[:4], ("answer", ("alice",), "96"), *COFFEE_CONCURRENT[5:]]))
    assert not late.valid and late.index == 5  # alice's call rings in [85, 95]


def test_the_concurrent_coffee_product_is_provably_bounded():
    # the once-edges of a product have one copy per place of the other branch (giveCoffee's test, the
    # calls' tests and answers): counted as the longest sequence an execution can take of them, the
    # bound was 56 steps (counted one per copy, 2758); the longest walk that takes each instance's
    # once-edges at most that often, and none of g after an edge that makes g true (horizon._longest_counted),
    # gives 12: what the executions have.
    # Its time bound is proven through the sum t + wait (timebounds._register_sums)
    from tgolc.compiler.api import load_model
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.horizon import action_bounds
    from tgolc.compiler.passes.timebounds import RegisterSum, _linear_rows, _register_sums, time_bound

    from tests.cases import EXAMPLES

    aut = compress(ground(load_model(EXAMPLES / "coffee_concurrent.gol")))
    shortest, longest = action_bounds(aut)
    assert longest == 12, longest  # what the executions have
    assert time_bound(aut, longest).proven
    pairs, _ = _register_sums(aut, list(_linear_rows(aut)))
    assert [(aut.registers.get(w, str(w)).split("@")[0], type(u)) for w, u in pairs.items()] == [("wait", RegisterSum)]


@pytest.mark.parametrize("case", [c for c in CONCURRENT_CASES if "interrupts" not in c.features])  # those loop: no bound
def test_the_length_bound_of_a_product_holds_every_execution(case):
    """horizon.action_bounds against the interpreter: no execution has more actions than the bound."""
    from tgolc.compiler.api import load_model
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.horizon import action_bounds

    model = load_model(case.program)
    _, most = action_bounds(compress(ground(model)), "actions")
    executions = interpret(model, all=True, limits=Limits(max_steps=case.horizon + 4)).executions
    assert executions and most is not None
    assert max(len(e.actions) for e in executions) <= most



def test_the_counted_walk_gives_up_before_it_starts_on_a_tour(tmp_path):
    """A tour over n places has 2^n count vectors: _longest_counted must not explore them (on TSPTW n40
    it spent 46 s reaching its state limit) but give up at once, leaving the plain bound; the
    concurrent example's product (4 instances) is explored."""
    from tgolc.compiler.api import load_model
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.horizon import _once_edges, action_bounds, counted_walk_fits

    places = [f"p{i}" for i in range(8)]
    (tmp_path / "tour.gol").write_text(
        f"sort P = {{{', '.join(places)}}};\nfluent seen(p: P) {{ true after visit(p, t); }}\n"
        "action visit(p: P, t) poss not seen(p);\n"
        "main { while some p (not seen(p)) do pi p: P [ visit(p, now + 1) ] endwhile }\n")
    aut = compress(ground(load_model(tmp_path / "tour.gol")))
    limits = [(ids, 1 if after is None else 2, g) for ids, after, g in _once_edges(aut)[2]]
    assert len(limits) == len(places)
    assert not counted_walk_fits(len(aut.nodes), limits * 3)  # 2^24 vectors
    assert counted_walk_fits(1432, limits[:4] * 1)
    _, most = action_bounds(aut, "actions")
    assert most is not None and most >= len(places)


@pytest.mark.parametrize("program", ["coffee_concurrent.gol", "coffee.gol", "../tests/cases/programs/pconc.gol"])
def test_strongly_connected_components_are_mutual_reachability(program):
    """horizon._components (which replaced one search per once-edge candidate: a 16-place tour's
    analysis took 12 s) against reachability: two nodes share a component iff each reaches the other,
    here without the edges that make some instance true (as _once_edges asks)."""
    from tgolc.compiler.api import load_model
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.horizon import _components, _reached

    from tests.cases import EXAMPLES

    aut = compress(ground(load_model(EXAMPLES / program)))
    adds = sorted({e.eid for n in aut.nodes for e in n.acts if (e.effects or aut.effects[e.action]).adds})
    for blocked in (set(), set(adds[::2]), set(adds)):
        comp = _components(aut, blocked)
        nodes = range(0, len(aut.nodes), max(1, len(aut.nodes) // 60))  # a sample of the pairs
        reach = {a: _reached(aut, {a}, blocked) for a in nodes}
        for a in nodes:
            for b in nodes:
                assert (comp[a] == comp[b]) == (b in reach[a] and a in reach[b]), (a, b)
