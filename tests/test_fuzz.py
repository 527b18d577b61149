"""Bad input never breaks the tool: random and mutated .gol sources (truncated, wrong tokens,
unbalanced brackets, unknown names, large numbers, deep nesting, non-UTF-8 bytes, empty files) and
malformed schedule JSON end either with valid output or with a clean `FILE:LINE:COL: kind: message`
error and exit status 2; never a traceback, an internal error, a crash or a hang. Programs that loop
or recurse without end stop with a message that names the bound that stopped them.

The CLI runs in-process (compiler.cli.main, output captured with capsys) under an alarm, so that a
hang fails the test instead of stalling the suite; a few runs go through the installed command.
"""
from __future__ import annotations

import contextlib
import json
import re
import resource
import signal
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from compiler.cli import main
from tests.generators import fixed
from tests.generators.programs import cases
from tests.support import TGOLC

ROOT = Path(__file__).resolve().parent.parent
SOURCES = sorted((ROOT / "tests" / "cases" / "programs").glob("*.gol"))
LOCATED = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): (?P<kind>syntax error|error|unsupported|usage): \S")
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


def cli(capsys, *argv, seconds: int = 90) -> Run:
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


@pytest.mark.parametrize("name", list(SPECIFIC))
@pytest.mark.parametrize("command", ["interpret", "compile"])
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
KNOWN = {
    "deep-if": ("BUG: 500 nested `if`s end in `tgolc: error: the program is nested too deeply to process`, without "
                "FILE:LINE:COL (cli.main catches RecursionError and has no span)",
                A + "main { " + "if true then " * 500 + "a(1)" + " endif" * 500 + " }\n"),
    "deep-minus": ("BUG: as deep-if, for `a(------...1)` with 3000 unary minus", A + "main { a(" + "-" * 3000 + "1) }\n"),
    "long-sum": ("BUG: as deep-if, for a sum of 5000 terms (the left-nested Arith tree)",
                 A + "main { a(" + " + ".join(["1"] * 5000) + ") }\n"),
}


@pytest.mark.parametrize("name", list(FIXED))
def test_fixed_bad_input_bugs(capsys, tmp_path, name):
    """Regressions: these used to end in an internal error."""
    program = _write(tmp_path, FIXED[name][1])
    assert_clean(cli(capsys, *INTERPRET, program), program)


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=r)) for n, (r, _) in KNOWN.items()])
def test_known_bad_input_bugs(capsys, tmp_path, name):
    program = _write(tmp_path, KNOWN[name][1])
    assert_clean(cli(capsys, *INTERPRET, program), program)


LARGE = ("BUG: `tgolc compile` of a program with a constant of 10^15 or more (`action a(t); main { a(1000000000000000) }`) "
         "ends in `tgolc: internal error: ValueError: Cannot unpack invalid solution: Solution(status=UNKNOWN ...` "
         "(cvxpy, HiGHS gives up on the big-M rows scaled by the time bound T); at 10^400 it is `OverflowError: integer "
         "division result too large for a float`. `tgolc interpret` handles both. Expected: the schedule, or a "
         "located refusal naming the constant and the numeric limit (exit 2)")


@pytest.mark.parametrize("digits", [pytest.param(15, marks=pytest.mark.xfail(strict=True, reason=LARGE)),
                                    pytest.param(20, marks=pytest.mark.xfail(strict=True, reason=LARGE)),
                                    400])  # 400: refused by the parser as too long (regression)
def test_compile_with_a_very_large_constant(capsys, tmp_path, digits):
    program = _write(tmp_path, A + f"main {{ a(1{'0' * digits}) }}\n")
    run = cli(capsys, *COMPILE, program)
    assert_clean(run, program)
    assert run.status != 1, run  # the program has an execution: a schedule (0) or a refusal (2), not "none"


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
COUNTING = ("fluent count: number { initially 0; = count + 1 after tick(t); }\naction tick(t);\n"
            "main { {tick(now + 1)}*; ?(count >= 5000) }\n")


@pytest.mark.parametrize("text, bound", [
    (ENDLESS_ACTING, "--max-steps 40"), (ENDLESS_SILENT_LOOP, "--max-unfold 300"), (ENDLESS_RECURSION, "--max-unfold 300"),
    (COUNTING, "--max-steps 40")], ids=["acting-loop", "silent-loop", "silent-recursion", "counter"])
def test_interpreter_stops_endless_programs_and_names_the_bound(capsys, tmp_path, text, bound):
    program = _write(tmp_path, text)
    run = cli(capsys, "interpret", program, "--max-steps", "40", "--max-unfold", "300", seconds=60)
    assert run.status == 1, run
    assert bound in run.err and "no execution was found within them" in run.err


def test_interpreter_cuts_a_growing_stack_at_its_step_bound(capsys, tmp_path):
    program = _write(tmp_path, GROWING_STACK)
    run = cli(capsys, "interpret", program, "--all", "--max-steps", "6", seconds=60)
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
    done = subprocess.run([str(TGOLC), "compile", str(program)], capture_output=True, text=True, timeout=240)
    assert done.returncode == 1 and "no execution within horizon 1024" in done.stdout, done


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))


# regression (found while writing these tests; fixed in a5dc8df): grounding a growing return stack went on to the
# 200,000-state limit, each state keyed by its whole stack, so time and memory grew about quadratically (8000
# states took 24 s; the default limit hours and more than 15 GB) before the refusal
def test_compiler_refuses_a_growing_stack_promptly_and_names_the_bound(tmp_path):
    program = _write(tmp_path, GROWING_STACK)
    try:
        done = subprocess.run([str(TGOLC), "compile", str(program), "--horizon", "4"], capture_output=True, text=True,
                              timeout=30, preexec_fn=_limit_memory)
    except subprocess.TimeoutExpired:
        pytest.fail("tgolc compile did not answer within 30 s")
    assert_clean(Run(done.returncode, done.stdout, done.stderr), program)
    assert done.returncode == 2 and re.search(r"more than \d+", done.stderr), done.stderr


# ---------------------------------------------------------------------------------------------
# through the installed command
@pytest.mark.parametrize("name", ["empty", "non-utf8-in-comment", "coffee-truncated-3", "deep-unclosed", "unbalanced-open"])
def test_installed_command_reports_bad_input_cleanly(tmp_path, name):
    program = _write(tmp_path, SPECIFIC[name])
    for argv in (INTERPRET, COMPILE):
        done = subprocess.run([str(TGOLC), *argv, str(program)], capture_output=True, text=True, timeout=120)
        assert_clean(Run(done.returncode, done.stdout, done.stderr), program)


def test_installed_command_reports_a_malformed_schedule_cleanly(tmp_path):
    schedule = tmp_path / "s.json"
    schedule.write_bytes(json.dumps(GOOD).encode()[:-7])
    done = subprocess.run([str(TGOLC), "check", str(PROGRAM), str(schedule)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.startswith(f"tgolc: schedule error: {schedule}:1:")
    assert "Traceback" not in done.stderr
