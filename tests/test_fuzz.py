"""Bad input never breaks the tool: random and mutated .gol sources (truncated, wrong tokens,
unbalanced brackets, unknown names, large numbers, deep nesting, non-UTF-8 bytes, empty files) and
malformed schedule JSON end either with valid output or with a clean `FILE:LINE:COL: kind: message`
error and exit status 2; never a traceback, an internal error, a crash or a hang. Programs that loop
or recurse without end stop with a message that names the bound that stopped them.

The CLI runs in-process (compiler.cli.main, output captured with capsys) under an alarm, so that a
hang fails the test instead of stalling the suite; a few runs go through the installed command.
Alarms and timeouts are generous (HANG): they catch hangs, never a slow machine.
"""
from __future__ import annotations

import contextlib
import json
import re
import resource
import signal
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from tgolc.compiler.cli import main
from tgolc.compiler.deep_stack import on_deep_stack
from tgolc.compiler.semantics.limits import FRAMES_PER_LEVEL, MAX_NESTING

from tests.generators import fixed
from tests.generators.programs import cases
from tests.support import TGOLC

ROOT = Path(__file__).resolve().parent.parent
SOURCES = sorted((ROOT / "tests" / "cases" / "programs").glob("*.gol"))
LOCATED = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): (?P<kind>syntax error|file error|error|unsupported|usage): \S")
INTERPRET = ("interpret", "--max-steps", "6", "--max-unfold", "200", "--time-limit", "10")
COMPILE = ("compile", "--horizon", "3", "--time-limit", "20")


class Hang(BaseException):
    """Raised by the alarm; a BaseException, so that the CLI's `except Exception` cannot swallow it."""


@contextlib.contextmanager
def alarm(seconds: int):
    def ring(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@dataclass
class Run:
    status: int
    out: str
    err: str


HANG = 240  # seconds: an alarm that only catches a hang, never a slow (loaded) machine


def cli(capsys, *argv, seconds: int = HANG) -> Run:
    capsys.readouterr()
    with alarm(seconds):
        try:
            status = main([str(a) for a in argv])
        except SystemExit as e:  # argparse
            status = e.code if isinstance(e.code, int) else 2
    out, err = capsys.readouterr()
    return Run(status, out, err)


def assert_clean(run: Run, program: Path) -> None:
    """Valid output (0), a clean "no schedule" answer (1), or a located error (2); nothing else."""
    assert "Traceback" not in run.out + run.err
    assert "internal error" not in run.err and "solver error" not in run.err, run.err
    assert run.status in (0, 1, 2), run
    if run.status == 2:
        head = run.err.splitlines()[0] if run.err else ""
        m = LOCATED.match(head)
        assert m, f"not FILE:LINE:COL: ...: {head!r}"
        assert Path(m["file"]).resolve() == program.resolve()
        text = program.read_bytes().decode("utf-8", errors="replace")
        assert 1 <= int(m["line"]) <= text.count("\n") + 1 and int(m["col"]) >= 1
    elif run.status == 0:
        assert "step" in run.out.splitlines()[0]


# ---------------------------------------------------------------------------------------------
# mutated sources
TOKENS = [";", "{", "}", "(", ")", "[", "]", "|", "*", "?", ",", ":", "=", "<=", "=>", "pi", "if", "then",
          "endif", "while", "do", "endwhile", "proc", "endproc", "main", "nil", "not", "and", "some", "all",
          "now", "start", "zz", "123456789", "1.5", "0.0001", "-", "/", "/ 0", "%", "//", '"', "'", "≤", "¬",
          "$", "\t", "\n", "\r\n", "\f", "\u2028", "include \"nope.gol\";"]
BAD_BYTES = [b"\xff", b"\xfe\xfe", b"\xc3", b"\xe2\x82", b"\x80", b"\x00"]


def _base_texts():
    return st.sampled_from([p.read_text(encoding="utf-8") for p in SOURCES]) | cases(max_horizon=2).map(lambda c: c.text)


@st.composite
def mutated_sources(draw) -> bytes:
    data = draw(_base_texts()).encode("utf-8")
    for _ in range(draw(st.integers(1, 3))):
        data = _mutate(draw, data)
    return data


def _mutate(draw, data: bytes) -> bytes:
    op = draw(st.sampled_from(["truncate", "delete", "insert", "rename", "bracket", "line", "bytes", "number"]))
    at = draw(st.integers(0, len(data)))
    if op == "truncate":
        return data[:at]
    if op == "delete":
        return data[:at] + data[at + draw(st.integers(1, 12)):]
    if op == "insert":
        return data[:at] + draw(st.sampled_from(TOKENS)).encode("utf-8") + data[at:]
    if op == "rename":  # one name becomes an unknown one (or a near miss)
        names = sorted(set(re.findall(rb"[A-Za-z_][A-Za-z0-9_]*", data))) or [b"x"]
        old = draw(st.sampled_from(names))
        return data.replace(old, draw(st.sampled_from([b"zz", old + b"x", old[:-1] or b"q"])), 1)
    if op == "bracket":  # unbalanced: one bracket removed or doubled
        spots = [i for i, c in enumerate(data) if c in b"{}()[]"] or [0]
        i = draw(st.sampled_from(spots))
        return data[:i] + data[i + 1:] if draw(st.booleans()) else data[:i] + data[i:i + 1] + data[i:]
    if op == "line":  # a line deleted, duplicated or moved
        lines = data.split(b"\n")
        i, j = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["delete", "duplicate", "move"]))
        line = lines.pop(i) if kind != "duplicate" else lines[i]
        if kind != "delete":
            lines.insert(j, line)
        return b"\n".join(lines)
    if op == "bytes":
        return data[:at] + draw(st.sampled_from(BAD_BYTES)) + data[at:]
    return data[:at] + draw(st.sampled_from([b"4294967296", b"0.000000001", b"99999999", b"10.25"])) + data[at:]




@fixed(200)
@given(mutated_sources())
def test_mutated_sources_are_interpreted_or_reported_cleanly(capsys, tmp_path, data):
    program = tmp_path / "fuzz.gol"
    program.write_bytes(data)
    assert_clean(cli(capsys, *INTERPRET, program), program)


@fixed(120)
@given(mutated_sources())
def test_mutated_sources_are_compiled_or_reported_cleanly(capsys, tmp_path, data):
    program = tmp_path / "fuzz.gol"
    program.write_bytes(data)
    assert_clean(cli(capsys, *COMPILE, program), program)


_GOL_CHARS = st.sampled_from(list("abtxyz_019 .;,:(){}[]|*?=<>!+-/%'\"\n\t") + ["pi ", "if ", "main ", "action ", "≤"])


@fixed(150)
@given(st.lists(_GOL_CHARS, max_size=80).map("".join).map(str.encode) | st.binary(max_size=120))
def test_random_text_and_bytes_are_reported_cleanly(capsys, tmp_path, data):
    program = tmp_path / "random.gol"
    program.write_bytes(data)
    assert_clean(cli(capsys, *INTERPRET, program), program)


# ---------------------------------------------------------------------------------------------
# specific bad inputs
def _write(tmp_path, text: str | bytes, name: str = "bad.gol") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    return path


COFFEE = (ROOT / "examples" / "coffee_robot.gol").read_text(encoding="utf-8")
A = "action a(t);\n"
SPECIFIC = {
    "empty": "",
    "blank": " \n\t\n",
    "comment-only": "% nothing here\n",
    "bom": "\ufeff" + A + "main { a(1) }\n",
    "nul-byte": A + "main { a(1)\x00 }\n",
    "non-utf8-first-byte": b"\xff" + A.encode() + b"main { a(1) }\n",
    "non-utf8-in-comment": A.encode() + b"% caf\xe9\nmain { a(1) }\n",
    "truncated-utf8": A.encode() + b"main { ?(1 \xe2\x89",
    "unbalanced-open": A + "main { { a(1) }\n",
    "unbalanced-close": A + "main { a(1) } }\n",
    "unbalanced-paren": A + "main { a((1) }\n",
    "unknown-name": A + "main { a(zz) }\n",
    "unknown-everywhere": "action a(t) poss zz;\nmain { qq; a(1) }\n",
    "only-main": "main {",
    "deep-braces": A + "main { " + "{" * 3000 + "a(1)" + "}" * 3000 + " }\n",
    "deep-brackets": A + "main { " + "[" * 2000 + "a(1)" + "]" * 2000 + " }\n",
    "deep-parentheses": A + "main { a(" + "(" * 3000 + "1" + ")" * 3000 + ") }\n",
    "deep-unclosed": A + "main { " + "{" * 5000,
    "long-sequence": A + "main { " + "; ".join(["a(now)"] * 3000) + " }\n",
    "long-choice": A + "main { " + " | ".join(["a(1)"] * 3000) + " }\n",
    "long-name": A + "main { " + "b" * 100000 + "(1) }\n",
    "long-line": A + "main { a(1) }" + " " * 200000 + "x\n",
    "twelve-digits": A + "main { a(123456789012) }\n",
    "tiny-decimal": A + "main { a(0." + "0" * 300 + "1) }\n",
}
SPECIFIC.update({f"coffee-truncated-{k}": COFFEE[: len(COFFEE) * k // 8] for k in range(1, 8)})


# the largest inputs through the compiler take the longest: in the long runs only (tests/conftest.py)
LONG_INPUTS = {("compile", "long-sequence"), ("compile", "long-choice")}


@pytest.mark.parametrize("command, name", [
    pytest.param(command, name, marks=[pytest.mark.long] if (command, name) in LONG_INPUTS else [])
    for command in ("interpret", "compile") for name in SPECIFIC])
def test_specific_bad_input(capsys, tmp_path, name, command):
    program = _write(tmp_path, SPECIFIC[name])
    argv = INTERPRET if command == "interpret" else COMPILE
    assert_clean(cli(capsys, *argv, program), program)


FIXED = {
    "digits-5000": ("BUG: a number literal of more than 4300 digits ends in `tgolc: internal error: ValueError: Exceeds "
                    "the limit (4300 digits) for integer string conversion` (exit 1): the parser builds "
                    "Fraction(token) under Python's int_max_str_digits; expected a located error (or the value)",
                    A + "main { a(1" + "0" * 5000 + ") }\n"),
    "decimal-5000": ("BUG: as digits-5000, for a decimal with 5000 places", A + "main { a(0." + "0" * 5000 + "1) }\n"),
}
# Regressions (these used to end in `tgolc: error: the program is nested too deeply to process`, without
# FILE:LINE:COL): deep nesting runs on a stack sized for MAX_NESTING levels (compiler/cli.py), and a sum of
# any length is one level (a balanced tree of additions, compiler/semantics/resolve.py)
DEEP = {
    "deep-if": (A + "main { " + "if true then " * 500 + "a(1)" + " endif" * 500 + " }\n", "1"),
    "deep-minus": (A + "main { a(" + "-" * 3000 + "1) }\n", "1"),
    "long-sum": (A + "main { a(" + " + ".join(["1"] * 5000) + ") }\n", "5000"),
    "long-difference": (A + "main { a(20000" + " - 1" * 19999 + ") }\n", "1"),
    "long-product": (A + "main { a(" + " * ".join(["1"] * 4000) + ") }\n", "1"),
    "deep-not": (A + "main { ?(" + "not " * 4000 + "true); a(1) }\n", "1"),
    "deep-some": (A + "main { ?(" + "".join(f"some x{i} (" for i in range(2000)) + "true" + ")" * 2000 + "); a(1) }\n",
                  "1"),
}


@pytest.mark.parametrize("name", [pytest.param(n, marks=[pytest.mark.long] if n == "long-difference" else [])
                                  for n in DEEP])
def test_deep_programs_are_interpreted(capsys, tmp_path, name):
    text, time = DEEP[name]
    program = _write(tmp_path, text)
    run = cli(capsys, "interpret", program)
    assert run.status == 0, run
    assert run.out.splitlines()[1].split() == ["1", time, "a"], run.out


@pytest.mark.parametrize("name", ["deep-if", "deep-minus", "long-product", "deep-not"])
def test_deep_programs_are_compiled(capsys, tmp_path, name):
    program = _write(tmp_path, DEEP[name][0])
    run = cli(capsys, "compile", program)
    assert run.status == 0 and "optimal: makespan = 1 " in run.out, run


class Interrupted(BaseException):
    pass


def test_an_interrupted_deep_stack_run_keeps_the_recursion_limit_while_its_worker_runs():
    """Regression: when the wait in `on_deep_stack` was interrupted (the alarm of `cli` above, or Ctrl-C),
    its `finally` put back Python's recursion limit of 1000 while the worker thread was still thousands of
    frames deep, and CPython aborted the whole test run (fatal stack overflow, exit 134)."""
    previous = sys.getrecursionlimit()
    assert on_deep_stack(sys.getrecursionlimit) >= FRAMES_PER_LEVEL * MAX_NESTING
    assert sys.getrecursionlimit() == previous  # a run that ends puts the limit back
    started, release, finished = threading.Event(), threading.Event(), threading.Event()

    def job():
        started.set()
        release.wait(60)
        finished.set()

    def ring(signum, frame):
        raise Interrupted()

    handler = signal.signal(signal.SIGALRM, ring)
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.5)
        with pytest.raises(Interrupted):
            on_deep_stack(job)
        assert started.is_set() and not finished.is_set()
        assert sys.getrecursionlimit() >= FRAMES_PER_LEVEL * MAX_NESTING  # the worker still runs
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, handler)
        release.set()
        finished.wait(60)
        sys.setrecursionlimit(previous)


def test_a_time_summing_several_constants_compiles(capsys, tmp_path):
    program = _write(tmp_path, A + "main { a(" + " + ".join(["1"] * 10) + ") }\n")
    run = cli(capsys, "compile", program)
    assert run.status == 0 and "optimal: makespan = 10 " in run.out, run


@pytest.mark.parametrize("where, text, line, column", [
    # the k-th `if` is k + 2 deep (the file, main) on line k + 2: the condition of the one on line 5000 is 5001 deep
    ("statements", A + "main {\n" + "if true then\n" * 5001 + "a(1)" + " endif" * 5001 + "\n}\n", 5000, 4),
    ("unary-minus", A + "main { a(" + "-" * 6000 + "1) }\n", 2, 10 + 4996),
    ("product", A + "main { a(" + " * ".join(["1"] * 6000) + ") }\n", 2, 12 + 4 * 1002),
])
def test_nesting_beyond_the_limit_is_refused_where_it_passes_it(capsys, tmp_path, where, text, line, column):
    program = _write(tmp_path, text)
    for command in ("interpret", "compile"):
        run = cli(capsys, command, program)
        assert_clean(run, program)
        assert run.status == 2 and f"nested more than {MAX_NESTING} levels deep" in run.err, run
        assert run.err.startswith(f"{program}:{line}:{column}: error: "), run.err


def test_nesting_at_the_limit_passes_through_the_installed_command(tmp_path):
    """The deep stack in a fresh process (the in-process runs share pytest's main thread)."""
    levels = MAX_NESTING - 10  # the enclosing start, main, call and argument list count too
    program = _write(tmp_path, A + "main { a(" + "-" * (levels - levels % 2) + "1) }\n")
    run = subprocess.run([str(TGOLC), "interpret", str(program)], capture_output=True, text=True, timeout=HANG)
    assert run.returncode == 0 and run.stdout.splitlines()[1].split() == ["1", "1", "a"], run


LARGE = ("`tgolc compile` of a program with a constant of 10^15 or more (`action a(t); main { a(1000000000000000) }`) "
         "used to end in `tgolc: internal error: ValueError: Cannot unpack invalid solution: ...` (cvxpy, HiGHS gives up "
         "on the big-M rows scaled by the time bound T); at 10^400 it was `OverflowError: integer division result too "
         "large for a float`. Now refused at the number, naming it and the limit (compiler/semantics/limits.py)")


@pytest.mark.parametrize("digits", [15, 20, 400])  # 400: refused by the parser as too long (regression)
def test_compile_with_a_very_large_constant(capsys, tmp_path, digits):
    """Regression (see LARGE)."""
    program = _write(tmp_path, A + f"main {{ a(1{'0' * digits}) }}\n")
    run = cli(capsys, *COMPILE, program)
    assert_clean(run, program)
    assert run.status == 2, run
    if digits < 400:
        assert run.err.startswith(f"{program}:2:10: unsupported: the number 1{'0' * digits} is too large"), run.err
        assert "below 10^13" in run.err.splitlines()[0]
        assert cli(capsys, *INTERPRET, program).status == 0  # the interpreter is exact: any size


@pytest.mark.parametrize("name, text, line, column", [
    ("literal-in-data", "sort S = {s};\nfunction f(S): number;\nf(s) = 20000000000000;\n" + A + "main { a(f(s)) }\n",
     3, 8),
    ("computed-by-a-rule", "sort S = {s};\nfunction f(S): number;\nfunction g(S): number;\ng(s) = 10000000;\n"
     "f(x) = g(x) * g(x);\n" + A + "main { a(f(s)) }\n", 5, 1),
    ("start", "initially start = -10000000000000;\n" + A + "main { a(now) }\n", 1, 20),
    ("relation-row", "relation r(number);\nr(5);\nr(10000000000000);\n" + A + "main { pi x { ?(r(x)); a(x) } }\n", 3, 3),
    ("computed-in-the-program", A + "main { pi x { ?(x >= 1000000 * 10000000); a(x) } }\n", 2, 22),
    ("sum-of-literals", A + "main { a(9999999999999 + 1) }\n", 2, 10),
    ("effect", "fluent c: number { initially 0; = c + 10000000000000 after a(t); }\n" + A + "main { a(1) }\n"
     "minimize c;\n", 1, 39),
])
def test_compile_refuses_a_large_number_at_its_place(capsys, tmp_path, name, text, line, column):
    program = _write(tmp_path, text)
    run = cli(capsys, *COMPILE, program)
    assert run.status == 2 and run.err.startswith(f"{program}:{line}:{column}: unsupported: the number "), run.err
    assert "too large for the MILP compiler" in run.err and "below 10^13" in run.err, run.err


def test_compile_refuses_a_large_number_in_the_objective_option(capsys, tmp_path):
    program = _write(tmp_path, A + "main { a(1) }\n")
    run = cli(capsys, "compile", "--objective", "minimize 100000000000000 * now", program)
    assert run.status == 2 and run.err.startswith("<--objective>:1:10: unsupported: the number 100000000000000 "), run.err


def test_compile_with_a_twelve_digit_window_is_exact(capsys, tmp_path):
    k = 10**12
    program = _write(tmp_path, "action a(t);\naction b(t);\n"
                     f"main {{ pi x {{ ?(x >= {k} and x <= {k} + 1); a(x); b(now + 0.5) }} | b({k} + 3) }}\n")
    run = cli(capsys, "compile", program)
    assert run.status == 0 and f"makespan = {2 * k + 1}/2" in run.out, run


# ---------------------------------------------------------------------------------------------
# malformed schedules: `tgolc check PROGRAM SCHEDULE`
PROGRAM = ROOT / "tests" / "cases" / "programs" / "fluent_time.gol"
GOOD = {"format": "tgolc-schedule/1", "program": str(PROGRAM), "status": "execution",
        "actions": [{"name": "buy", "args": ["p"], "time": "1"}, {"name": "buy", "args": ["q"], "time": "5"},
                    {"name": "use", "args": [], "time": "5"}]}
_JSON_VALUES = st.sampled_from([None, True, 0, -1, 1.5, "", "x", "1/0", "nan", "1e999", [], {}, [[[]]], "p", "buy",
                                 "9" * 400, {"name": "use"}])


@st.composite
def bad_schedules(draw) -> bytes:
    doc = json.loads(json.dumps(GOOD))
    kind = draw(st.sampled_from(["value", "drop-key", "truncate", "byte", "wrap", "extra-action"]))
    if kind == "value":
        target = draw(st.sampled_from(["format", "actions", "action", "name", "args", "time", "arg", "objective"]))
        value = draw(_JSON_VALUES)
        i = draw(st.integers(0, 2))
        if target in ("format", "actions", "objective"):
            doc[target] = value
        elif target == "action":
            doc["actions"][i] = value
        elif target == "arg":
            doc["actions"][i]["args"] = [value]
        else:
            doc["actions"][i][target] = value
    elif kind == "drop-key":
        i = draw(st.integers(0, 2))
        del doc["actions"][i][draw(st.sampled_from(["name", "args", "time"]))]
    elif kind == "wrap":
        doc = draw(st.sampled_from([[doc], {"schedule": doc}, "doc"]))
    elif kind == "extra-action":
        doc["actions"].append(draw(st.fixed_dictionaries({"name": st.sampled_from(["use", "fly"]),
                                                          "args": st.lists(st.sampled_from(["p", "zz"]), max_size=2),
                                                          "time": st.sampled_from(["5", "4", "-1/2", "7.25"])})))
    data = json.dumps(doc).encode("utf-8")
    if kind == "truncate":
        data = data[: draw(st.integers(0, len(data) - 1))]
    if kind == "byte":
        i = draw(st.integers(0, len(data) - 1))
        data = data[:i] + draw(st.sampled_from([b"\xff", b"{", b"]", b",", b"\\", b"\"", b"\x00"])) + data[i + 1:]
    return data


@fixed(150)
@given(bad_schedules())
def test_malformed_schedules_are_checked_or_reported_cleanly(capsys, tmp_path, data):
    schedule = tmp_path / "s.json"
    schedule.write_bytes(data)
    run = cli(capsys, "check", PROGRAM, schedule)
    assert "Traceback" not in run.out + run.err and "internal error" not in run.err, run.err
    assert run.status in (0, 1, 2)
    if run.status == 2:
        assert run.err.startswith(f"tgolc: schedule error: {schedule}"), run.err
    else:
        assert run.out.startswith("valid" if run.status == 0 else "invalid at ")


def test_the_unmutated_schedule_is_valid(capsys, tmp_path):
    schedule = tmp_path / "s.json"
    schedule.write_text(json.dumps(GOOD), encoding="utf-8")
    assert cli(capsys, "check", PROGRAM, schedule).status == 0


# ---------------------------------------------------------------------------------------------
# programs without end: a clear message that names the bound
ENDLESS_ACTING = A + "main { while true do a(now + 1) endwhile }\n"
ENDLESS_SILENT_LOOP = A + "main { while true do nil endwhile; a(1) }\n"
ENDLESS_RECURSION = A + "proc p p endproc\nmain { p }\n"
GROWING_STACK = "action a(t);\naction b(t);\nproc p a(now + 1); {nil | p}; b(now + 1) endproc\nmain { p }\n"
FREE_STACK = "action a(t);\nproc p a(now) | {p; ?(true)} endproc\nmain { p }\n"  # frames that need no action
COUNTING = ("fluent count: number { initially 0; = count + 1 after tick(t); }\naction tick(t);\n"
            "main { {tick(now + 1)}*; ?(count >= 5000) }\n")


@pytest.mark.parametrize("text, bound", [
    (ENDLESS_ACTING, "--max-steps 40"), (ENDLESS_SILENT_LOOP, "--max-unfold 300"), (ENDLESS_RECURSION, "--max-unfold 300"),
    (COUNTING, "--max-steps 40")], ids=["acting-loop", "silent-loop", "silent-recursion", "counter"])
def test_interpreter_stops_endless_programs_and_names_the_bound(capsys, tmp_path, text, bound):
    program = _write(tmp_path, text)
    run = cli(capsys, "interpret", program, "--max-steps", "40", "--max-unfold", "300")
    assert run.status == 1, run
    assert bound in run.err and "no execution was found within them" in run.err


def test_interpreter_cuts_a_growing_stack_at_its_step_bound(capsys, tmp_path):
    program = _write(tmp_path, GROWING_STACK)
    run = cli(capsys, "interpret", program, "--all", "--max-steps", "6")
    assert run.status == 0 and "--max-steps 6" in run.err and "there may be more executions" in run.err


def test_compiler_on_a_loop_that_never_ends(capsys, tmp_path):
    program = _write(tmp_path, ENDLESS_ACTING)
    run = cli(capsys, "compile", program)
    assert run.status == 1 and "the program can never finish" in run.out, run


def test_compiler_refuses_a_silent_recursion_at_its_place(capsys, tmp_path):
    program = _write(tmp_path, ENDLESS_RECURSION)
    run = cli(capsys, "compile", program)
    assert_clean(run, program)
    assert run.status == 2 and "repeat without performing any action" in run.err


# regression: an action-free while loop was refused without FILE:LINE:COL
def test_compiler_refuses_a_silent_loop_at_its_place(capsys, tmp_path):
    program = _write(tmp_path, ENDLESS_SILENT_LOOP)
    run = cli(capsys, "compile", program)
    assert_clean(run, program)
    assert run.status == 2


def test_compiler_deepening_names_its_last_horizon(tmp_path):
    program = _write(tmp_path, COUNTING)
    done = subprocess.run([str(TGOLC), "compile", str(program)], capture_output=True, text=True, timeout=HANG)
    assert done.returncode == 1 and "no execution within horizon 1024" in done.stdout, done


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))


# regression (found while writing these tests; fixed in a5dc8df): grounding a growing return stack went on to the
# 200,000-state limit, each state keyed by its whole stack, so time and memory grew about quadratically (8000
# states took 24 s; the default limit hours and more than 15 GB) before the refusal. Now (issue 14) such a stack
# is grounded as deep as the horizon allows, each state keyed in a step; one whose frames need no action (which no
# horizon bounds) is still refused promptly, naming the bound
@pytest.mark.parametrize("text, horizon, refused", [(GROWING_STACK, "4", False), (FREE_STACK, "4", True)],
                         ids=["growing", "free"])
def test_compiler_grounds_a_growing_stack_promptly_or_refuses_and_names_the_bound(tmp_path, text, horizon, refused):
    program = _write(tmp_path, text)
    try:
        done = subprocess.run([str(TGOLC), "compile", str(program), "--horizon", horizon], capture_output=True, text=True,
                              timeout=HANG, preexec_fn=_limit_memory)  # it took hours; now a second or two
    except subprocess.TimeoutExpired:
        pytest.fail(f"tgolc compile did not answer within {HANG} s")
    assert_clean(Run(done.returncode, done.stdout, done.stderr), program)
    if refused:
        assert done.returncode == 2 and re.search(r"more than \d+", done.stderr), done.stderr
    else:
        assert done.returncode == 0 and f"among executions of at most {horizon} actions" in done.stdout, done.stdout


# ---------------------------------------------------------------------------------------------
# through the installed command
@pytest.mark.parametrize("name", ["empty", "non-utf8-in-comment", "coffee-truncated-3", "deep-unclosed", "unbalanced-open"])
def test_installed_command_reports_bad_input_cleanly(tmp_path, name):
    program = _write(tmp_path, SPECIFIC[name])
    for argv in (INTERPRET, COMPILE):
        done = subprocess.run([str(TGOLC), *argv, str(program)], capture_output=True, text=True, timeout=HANG)
        assert_clean(Run(done.returncode, done.stdout, done.stderr), program)


def test_installed_command_reports_a_malformed_schedule_cleanly(tmp_path):
    schedule = tmp_path / "s.json"
    schedule.write_bytes(json.dumps(GOOD).encode()[:-7])
    done = subprocess.run([str(TGOLC), "check", str(PROGRAM), str(schedule)], capture_output=True, text=True, timeout=HANG)
    assert done.returncode == 2 and done.stderr.startswith(f"tgolc: schedule error: {schedule}:1:")
    assert "Traceback" not in done.stderr
