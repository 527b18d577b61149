"""The trace checker, and the tgolc-schedule/1 JSON format it reads."""
from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import tempfile
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st
from tgolc.compiler.errors import ScheduleFormatError
from tgolc.runtime.checker import check_schedule
from tgolc.runtime.trace import FORMAT, Schedule, TimedAction, fmt_time, load_schedule, parse_time, schedule_from_json

from tests.cases import BY_ID, CASES, KINDS, Invalid, load, makespan, to_schedule
from tests.generators import fixed
from tests.support import interpreted

ANSWERS = [(c, i) for c in CASES for i in range(c.executions or 0)]
VALID = [(c, i) for c in CASES for i in range(len(c.valid))]
INVALID = [(c, i) for c in CASES for i in range(len(c.invalid))]


def _ids(pairs):
    return [f"{c.id}-{i + 1}" for c, i in pairs]


# ---------------------------------------------------------------------------------------------- the corpus
@pytest.mark.parametrize("case, i", ANSWERS, ids=_ids(ANSWERS))
def test_checker_accepts_every_interpreter_answer(case, i):
    schedule = interpreted(case).executions[i].schedule
    result = check_schedule(load(case.program), schedule)
    assert result.valid, result.render()
    assert result.kind is None and result.index is None


@pytest.mark.parametrize("case, i", VALID, ids=_ids(VALID))
def test_checker_accepts_valid_schedules(case, i):
    result = check_schedule(load(case.program), to_schedule(case.valid[i]))
    assert result.valid, result.render()
    assert result.render() == "valid: the schedule is an execution of the program"


@pytest.mark.parametrize("case, i", INVALID, ids=_ids(INVALID))
def test_checker_rejects_invalid_schedules(case, i):
    bad: Invalid = case.invalid[i]
    schedule = to_schedule(bad.schedule)
    result = check_schedule(load(case.program), schedule)
    assert not result.valid, bad.why
    assert (result.kind, result.index) == (bad.kind, bad.index), f"{bad.why}: {result.render()}"
    assert result.reason
    if bad.index is None:
        assert result.action is None
        assert "the end of the schedule" in result.render()
    else:
        assert result.action == schedule.actions[bad.index - 1]
        assert result.render().startswith(f"invalid at action {bad.index} (")


def test_corpus_covers_every_kind_and_feature():
    invalid = [bad for c in CASES for bad in c.invalid]
    assert len(invalid) >= 12
    assert {bad.kind for bad in invalid} == set(KINDS)
    features = {f for c in CASES for f in c.features}
    for needed in ("sequence", "choice", "pi-sort", "pi-relation", "real-pi", "if-else", "while", "star", "recursion",
                   "now", "numeric-fluent", "functional-fluent", "no-execution", "strict"):
        assert needed in features, needed
    own = [c for c in CASES if "programs" in c.program.parts]
    assert len(own) >= 8
    assert all(c.program.exists() for c in CASES)


@pytest.mark.parametrize("case", [c for c in CASES if c.best_makespan is not None], ids=lambda c: c.id)
def test_best_makespan_is_attained_by_a_valid_schedule(case):
    # the acceptance of every `valid` schedule is tested above
    if not case.attained:  # an open infimum: every execution is above it
        assert all(makespan(v) > case.best_makespan for v in case.valid)
        return
    assert case.best_makespan in {makespan(v) for v in case.valid}
    assert all(makespan(v) >= case.best_makespan for v in case.valid)


# regression: the pre-scan for unknown actions used to win over an earlier unmatchable step
@pytest.mark.parametrize("earlier, kind, index", [
    (("retime", 3, "91"), "constraint", 3),
    (("replace", 2, ("pickupCoffee", (), "80")), "mismatch", 2),
])
def test_first_failure_wins_over_a_later_unknown_action(earlier, kind, index):
    from tests.cases import COFFEE_PAPER, replace, retime

    op, at, arg = earlier
    steps = retime(COFFEE_PAPER, at, arg) if op == "retime" else replace(COFFEE_PAPER, at, arg)
    steps = replace(steps, 6, ("fly", (), "100"))
    result = check_schedule(load(BY_ID["coffee"].program), to_schedule(steps))
    assert (result.valid, result.kind, result.index) == (False, kind, index)


def test_checker_on_a_program_without_any_execution():
    result = check_schedule(load(BY_ID["no_execution"].program), to_schedule([("work", ("t1",), "5")]))
    assert not result.valid and result.kind == "unfinished" and result.index is None


def test_time_failure_names_the_culprit():
    case = BY_ID["lex_vs_makespan"]
    result = check_schedule(load(case.program), to_schedule([("a", (), "15"), ("b", (), "5")]))
    assert result.kind == "time" and "backwards" in result.reason
    assert result.span is not None  # points into the program
    assert "at " + result.span.location in result.render()


def test_check_does_not_depend_on_an_earlier_check():
    """The checker keeps no state between schedules (the store is restored)."""
    case = BY_ID["coffee"]
    model = load(case.program)
    first = check_schedule(model, to_schedule(case.invalid[0].schedule))
    assert check_schedule(model, to_schedule(case.valid[0])).valid
    again = check_schedule(model, to_schedule(case.invalid[0].schedule))
    assert (first.kind, first.index) == (again.kind, again.index)


# ---------------------------------------------------------------------------------------------- JSON round trip
def _write(tmp_path, text, name="s.json"):
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return str(path)


def test_json_document_shape():
    schedule = interpreted(BY_ID["real_pi"]).executions[0].schedule
    doc = json.loads(schedule.dumps())
    assert doc["format"] == FORMAT == "tgolc-schedule/1"
    assert doc["status"] == "execution"
    assert doc["objective"] == {"name": "makespan", "value": "6"}
    assert doc["actions"] == [{"name": "load", "args": [], "time": "7/3"}, {"name": "ship", "args": [], "time": "6"}]


@pytest.mark.parametrize("case", [c for c in CASES if c.executions], ids=lambda c: c.id)
def test_interpreter_answers_round_trip_through_a_file_and_stay_valid(case, tmp_path):
    for i, ex in enumerate(interpreted(case).executions):
        path = _write(tmp_path, ex.schedule.dumps() + "\n", f"{i}.json")
        back = load_schedule(path)
        assert back.actions == ex.schedule.actions
        assert back.program == ex.schedule.program
        assert back.status == ex.schedule.status
        assert back.objective == ex.schedule.objective
        assert back.to_json() == ex.schedule.to_json()
    assert check_schedule(load(case.program), back).valid


def test_load_schedule_reads_the_first_document_of_an_all_file(tmp_path):
    docs = [e.schedule.dumps() for e in interpreted(BY_ID["coffee"]).executions]
    back = load_schedule(_write(tmp_path, "\n".join(docs) + "\n"))
    assert back.objective == ("makespan", 165)


def test_load_schedule_accepts_pretty_printed_json_and_normalises_terms(tmp_path):
    doc = {"format": FORMAT, "actions": [{"name": "giveCoffee", "args": [" joe "], "time": "90"},
                                         {"name": "move", "args": ["f( a,g(b ,c) )", "cm"], "time": 161},
                                         {"name": "endGo", "args": ["office(joe)", "cm"], "time": " 80.5 "}]}
    back = load_schedule(_write(tmp_path, json.dumps(doc, indent=2)))
    assert [a.args for a in back.actions] == [("joe",), ("f(a, g(b, c))", "cm"), ("office(joe)", "cm")]
    assert [a.time for a in back.actions] == [90, 161, Fraction(161, 2)]
    assert back.objective is None


_names = st.text(st.sampled_from("abcxyz_"), min_size=1, max_size=6)
_terms = st.recursive(_names, lambda inner: st.builds(lambda f, xs: f"{f}({', '.join(xs)})", _names,
                                                      st.lists(inner, min_size=1, max_size=3)), max_leaves=5)
_times = st.fractions(min_value=-10**6, max_value=10**9, max_denominator=10**6)
_actions = st.builds(TimedAction, _names, st.lists(_terms, max_size=3).map(tuple), _times)


@fixed(240)
@given(st.lists(_actions, max_size=8), st.sampled_from(["execution", "no-execution"]),
       st.none() | st.tuples(_names, st.none() | _times))
def test_schedule_json_round_trip_property(actions, status, objective):
    schedule = Schedule(actions, "p.gol", status, objective)
    text = schedule.dumps()
    back = schedule_from_json(json.loads(text))
    assert back.actions == schedule.actions
    assert (back.program, back.status, back.objective) == ("p.gol", status, objective)
    assert back.dumps() == text
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "s.json")
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
        assert load_schedule(path).actions == schedule.actions


@pytest.mark.parametrize("text", ["0", "80", "-3", "161/2", "7/3", "-1/3", "10/4"])
def test_fmt_and_parse_time_are_inverse(text):
    value = parse_time(text, "here")
    assert parse_time(fmt_time(value), "here") == value
    assert fmt_time(value) == fmt_time(Fraction(text))


# ---------------------------------------------------------------------------------------------- malformed schedules
_A = '{"name": "a", "args": [], "time": "1"}'
MALFORMED = {
    "empty": "",
    "blank": "  \n\n",
    "not-json": "hello",
    "truncated": '{"format": "tgolc-schedule/1", "actions": [',
    "array": "[]",
    "string": '"tgolc-schedule/1"',
    "number": "42",
    "null": "null",
    "no-format": '{"actions": []}',
    "wrong-format": '{"format": "tgolc-schedule/2", "actions": []}',
    "format-not-string": '{"format": 1, "actions": []}',
    "no-actions": '{"format": "tgolc-schedule/1"}',
    "actions-object": '{"format": "tgolc-schedule/1", "actions": {}}',
    "action-not-object": '{"format": "tgolc-schedule/1", "actions": [1]}',
    "action-no-name": '{"format": "tgolc-schedule/1", "actions": [{"args": [], "time": "1"}]}',
    "name-not-string": '{"format": "tgolc-schedule/1", "actions": [{"name": 3, "args": [], "time": "1"}]}',
    "args-not-list": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": "x", "time": "1"}]}',
    "args-null": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": null, "time": "1"}]}',
    "arg-not-string": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [1], "time": "1"}]}',
    "no-time": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": []}]}',
    "time-null": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": null}]}',
    "time-bool": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": true}]}',
    "time-float": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": 1.5}]}',
    "time-list": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": ["1"]}]}',
    "time-word": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": "soon"}]}',
    "time-empty": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": ""}]}',
    "time-div-zero": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": "1/0"}]}',
    "time-nan": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": "nan"}]}',
    "time-inf": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": "inf"}]}',
    "time-NaN-literal": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": NaN}]}',
    "time-huge": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": "1e100"}]}',
    "time-tiny": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": "1e-100"}]}',
    "time-5000-digit-string": '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": "'
                              + "9" * 5000 + '"}]}',
    "objective-bad-value": '{"format": "tgolc-schedule/1", "actions": [], "objective": {"name": "m", "value": "x"}}',
    "second-action-bad": '{"format": "tgolc-schedule/1", "actions": [' + _A + ', {"name": "b"}]}',
    "bom": "\ufeff" + '{"format": "tgolc-schedule/1", "actions": []}',
    "latin-1": b'{"format": "tgolc-schedule/1", "actions": [{"name": "caf\xe9", "args": [], "time": "1"}]}',
    "binary": bytes(range(256)),
}


@pytest.mark.parametrize("name", list(MALFORMED))
def test_load_schedule_rejects_malformed_documents(name, tmp_path):
    path = _write(tmp_path, MALFORMED[name])
    with pytest.raises(ScheduleFormatError) as info:
        load_schedule(path)
    assert info.value.exit_status == 2
    assert str(info.value).startswith("tgolc: schedule error: ")


def test_load_schedule_missing_file_and_directory(tmp_path):
    for path in (tmp_path / "absent.json", tmp_path):
        with pytest.raises(ScheduleFormatError):
            load_schedule(str(path))


# regression (issue 10, item 12): `tgolc check PROG /dev/zero` read without end, a FIFO blocked forever;
# schedule files are read as programs are (compiler/source.py read_file): regular files of a bounded size
_LOAD = ("import sys\nfrom tgolc.runtime.trace import load_schedule\nfrom tgolc.compiler.errors import ScheduleFormatError\n"
         "try:\n    load_schedule(sys.argv[1])\nexcept ScheduleFormatError as e:\n    print(e.render())\n    sys.exit(0)\n"
         "sys.exit(3)\n")


def _limited():
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))


@pytest.mark.parametrize("kind, message", [("device", "it is a device, not a regular file"),
                                           ("fifo", "it is a FIFO (named pipe), not a regular file")])
def test_load_schedule_reads_only_regular_files(tmp_path, kind, message):
    path = tmp_path / "s.json"
    if kind == "fifo":
        os.mkfifo(path)
    else:
        path.symlink_to("/dev/zero")
    # in a process of its own, with 2 GiB of address space: the timeout only catches a hang
    done = subprocess.run([sys.executable, "-c", _LOAD, str(path)], timeout=120, capture_output=True, text=True,
                          preexec_fn=_limited)
    assert done.returncode == 0, done
    assert done.stdout.strip() == f"tgolc: schedule error: cannot read schedule {path}: {message}"


def test_load_schedule_refuses_a_file_larger_than_the_limit(tmp_path):
    from tgolc.compiler.semantics.limits import MAX_SCHEDULE_BYTES
    path = tmp_path / "s.json"
    with open(path, "wb") as fh:  # sparse
        fh.truncate(MAX_SCHEDULE_BYTES + 1)
    with pytest.raises(ScheduleFormatError, match="it is larger than 64 MiB"):
        load_schedule(str(path))


@pytest.mark.parametrize("field", ["name", "args"])
def test_a_terminal_escape_in_a_schedule_is_refused_and_shown_escaped(tmp_path, field):
    action = {"name": "a", "args": [], "time": "1"}
    action[field] = "\x1b]0;owned\x07" if field == "name" else ["\x1b[2J"]
    path = _write(tmp_path, json.dumps({"format": FORMAT, "actions": [action]}))
    with pytest.raises(ScheduleFormatError, match="action 1: .* contains a control character") as info:
        load_schedule(path)
    assert "\x1b" not in info.value.render() and "\\u001b" in info.value.render()


def test_invalid_json_error_has_a_position(tmp_path):
    path = _write(tmp_path, '{"format": "tgolc-schedule/1",\n "actions": [,]}')
    with pytest.raises(ScheduleFormatError, match=r"s\.json:2:\d+: invalid JSON"):
        load_schedule(path)


# regression (142a2d9): json's ValueError escaped for an integer literal of more than 4300 digits
def test_load_schedule_rejects_a_huge_integer_literal(tmp_path):
    path = _write(tmp_path, '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": '
                  + "9" * 5000 + "}]}")
    with pytest.raises(ScheduleFormatError):
        load_schedule(path)


# regression (142a2d9): json's RecursionError escaped for deeply nested JSON
def test_load_schedule_rejects_deeply_nested_json(tmp_path):
    path = _write(tmp_path, '{"format": "tgolc-schedule/1", "actions": [], "x": ' + "[" * 100000 + "]" * 100000 + "}")
    with pytest.raises(ScheduleFormatError):
        load_schedule(path)


# regression (142a2d9): a time such as "1e100000000" made Fraction build 10**100000000 before the size check,
# so loading a 90-byte schedule took minutes instead of failing at once
def test_load_schedule_rejects_a_huge_exponent_quickly(tmp_path):
    path = _write(tmp_path, '{"format": "tgolc-schedule/1", "actions": [{"name": "a", "args": [], "time": "1e100000000"}]}')
    code = ("import sys\nfrom tgolc.runtime.trace import load_schedule\nfrom tgolc.compiler.errors import ScheduleFormatError\n"
            "try:\n    load_schedule(sys.argv[1])\nexcept ScheduleFormatError:\n    sys.exit(0)\nsys.exit(3)\n")
    try:
        # minutes before the fix; 60 s only catches that, however loaded the machine (never a timing test)
        done = subprocess.run([sys.executable, "-c", code, path], timeout=60, capture_output=True)
    except subprocess.TimeoutExpired:
        pytest.fail("load_schedule did not return within 60 seconds")
    assert done.returncode == 0


_json = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12)
_entry = st.dictionaries(st.sampled_from(["name", "args", "time", "x"]),
                         _json | st.sampled_from(["a", "80", "1/2", "-3", "1/0", "x"]) | st.lists(st.text(max_size=5)),
                         max_size=4)
_docs = st.fixed_dictionaries({"format": st.just(FORMAT) | _json}, optional={
    "actions": st.lists(_entry, max_size=3) | _json, "objective": _json, "status": _json, "program": _json})


@fixed(800)
@given(_json | _docs)
def test_schedule_from_json_raises_only_schedule_format_error(doc):
    try:
        schedule = schedule_from_json(doc)
    except ScheduleFormatError:
        return
    assert isinstance(schedule, Schedule)
    assert all(isinstance(a.time, Fraction) for a in schedule.actions)


@fixed(800)
@given(st.binary(max_size=200) | st.text(max_size=200).map(lambda s: s.encode("utf-8")))
def test_load_schedule_raises_only_schedule_format_error(data):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "s.json")
        with open(path, "wb") as fh:
            fh.write(data)
        try:
            load_schedule(path)
        except ScheduleFormatError:
            pass


# ---------------------------------------------------------------------------------------------- mutations
RIGID = [c for c in CASES if "rigid" in c.features]


def _objects(case) -> list[str]:
    model = load(case.program)
    return sorted({str(o) for sort in model.sorts.values() for o in sort.elems})


@st.composite
def _mutated(draw):
    case = draw(st.sampled_from(RIGID))
    steps = list(draw(st.sampled_from(case.answers)))
    names = sorted(load(case.program).actions)
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["drop", "dup", "swap", "retime", "rename", "reargue", "append"]))
        if op == "append" or not steps:
            name = draw(st.sampled_from(names))
            arity = len(load(case.program).actions[name].params)
            args = tuple(draw(st.sampled_from(_objects(case) or ["x"])) for _ in range(arity))
            steps.insert(draw(st.integers(0, len(steps))), (name, args, draw(st.sampled_from(["0", "3", "6", "10"]))))
            continue
        i = draw(st.integers(0, len(steps) - 1))
        name, args, time = steps[i]
        if op == "drop":
            del steps[i]
        elif op == "dup":
            steps.insert(i, steps[i])
        elif op == "swap" and len(steps) > 1:
            j = draw(st.integers(0, len(steps) - 1))
            steps[i], steps[j] = steps[j], steps[i]
        elif op == "retime":
            steps[i] = (name, args, str(Fraction(time) + draw(st.sampled_from([-2, -1, Fraction(-1, 2), Fraction(1, 3), 1]))))
        elif op == "rename":
            steps[i] = (draw(st.sampled_from(names)), args, time)
        elif op == "reargue" and args:
            k = draw(st.integers(0, len(args) - 1))
            steps[i] = (name, args[:k] + (draw(st.sampled_from(_objects(case))),) + args[k + 1:], time)
    return case, steps


@fixed(800)
@given(_mutated())
def test_on_rigid_programs_the_checker_accepts_exactly_the_interpreter_answers(mutation):
    """Where the program fixes every time, a schedule is an execution iff it is one of the answers."""
    case, steps = mutation
    result = check_schedule(load(case.program), to_schedule(steps))
    if len(steps) <= case.horizon:
        assert result.valid == (steps in case.answers), (steps, result.render())
    if not result.valid:
        assert result.kind in KINDS
        assert result.index is None or 1 <= result.index <= len(steps)
        if result.index is not None:
            assert (result.action.name, result.action.args) == steps[result.index - 1][:2]


# ---------------------------------------------------------------------------------------------- no solver
@pytest.fixture
def without_z3(monkeypatch):
    """Make every way the store can reach z3 an error."""
    from tgolc.runtime import store

    def asked(*args, **kwargs):
        raise AssertionError("the store asked z3")
    monkeypatch.setattr(store._Z3Mirror, "check", asked)
    monkeypatch.setattr(store, "z3_choose_times", asked)


NO_SOLVER_VALID = [(c, i) for c, i in VALID if c.id in ("coffee", "singing")]
NO_SOLVER_INVALID = [(c, i) for c, i in INVALID if c.id in ("coffee", "singing")]


@pytest.mark.parametrize("case, i", NO_SOLVER_VALID, ids=_ids(NO_SOLVER_VALID))
def test_checking_coffee_evaluates_without_a_solver(without_z3, case, i):
    """Once the store names `t + wait`, every constraint coffee states is a bound or a difference,
    and the schedule gives every time: the checker decides by exact shortest paths over known
    values, and z3 is never asked."""
    assert check_schedule(load(case.program), to_schedule(case.valid[i])).valid


@pytest.mark.parametrize("case, i", NO_SOLVER_INVALID, ids=_ids(NO_SOLVER_INVALID))
def test_rejecting_coffee_schedules_needs_no_solver(without_z3, case, i):
    bad = case.invalid[i]
    result = check_schedule(load(case.program), to_schedule(bad.schedule))
    assert (result.valid, result.kind, result.index) == (False, bad.kind, bad.index), bad.why


# ---------------------------------------------------------------------------------------------
# exogenous actions in a schedule (issue 14): the world performed them where the schedule has them; the
# program goes on from the situation they leave (their effects apply, `now` is their time)
@pytest.mark.parametrize("steps", [
    [("work", (), "2"), ("alarm", (), "3"), ("evacuate", (), "4")],  # the program reacts to the alarm
    [("work", (), "2"), ("alarm", (), "3"), ("alarm", (), "3"), ("evacuate", (), "4")],  # twice: possible again
    [("work", (), "2"), ("work", (), "5"), ("alarm", (), "6")],  # after the program has ended
], ids=["react", "twice", "after-the-end"])
def test_a_history_with_the_worlds_actions_is_an_execution(steps):
    result = check_schedule(load(BY_ID["exogenous_alarm"].program), to_schedule(steps))
    assert result.valid, result.render()


def test_the_world_acts_before_the_programs_next_test():
    """The alarm at 1 comes before the program's first test, so `now + 2` is 3 there (not 2): the world's
    action takes place right after the action before it."""
    model = load(BY_ID["exogenous_alarm"].program)
    result = check_schedule(model, to_schedule([("alarm", (), "1"), ("work", (), "2")]))
    assert not result.valid and result.kind == "constraint" and result.index == 2


# ---------------------------------------------------------------------------------------------- derivation hints
# The exact re-timing records how the semantics derived a schedule (Schedule.derivation); the checker
# follows that derivation first and searches only when following it fails. A hint may make the check
# cheaper, never change its verdict.
def _derived(case, steps):
    """The schedule of `steps`' actions as runtime/retime.py times it, with the derivation it records."""
    from tgolc.compiler.result import Objective
    from tgolc.runtime.retime import retime

    model = load(case.program)
    retimed = retime(model, [(name, tuple(args)) for name, args, _ in steps], Objective.of_model(model), "")
    assert retimed is not None
    return model, retimed.schedule


def _follows(model, schedule, derivation) -> bool:
    from tgolc.runtime.checker import _follows as follows
    from tgolc.runtime.semantics import Limits

    trace = [(a.name, a.args, a.time) for a in schedule.actions]  # under the bindings it was recorded under
    return follows(model, trace, Limits(max_steps=len(trace) + 1), derivation, None, schedule.hints)


def _wrong(derivation: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Derivations that are not this one: each choice one further, the path cut short, one made longer."""
    bumped = tuple(k + 1 for k in derivation)
    last = max((i for i, k in enumerate(derivation) if k > 0), default=len(derivation) - 1)
    other = derivation[:last] + (derivation[last] + 1,) + derivation[last + 1:]
    return [bumped, other, derivation[:-1], derivation + (0,), ()]


HINTED = VALID


@pytest.mark.parametrize("case, i", HINTED, ids=_ids(HINTED))
def test_the_retimed_derivation_is_followed_and_a_wrong_one_changes_no_verdict(case, i):
    model, schedule = _derived(case, case.valid[i])
    assert schedule.derivation is not None
    assert _follows(model, schedule, schedule.derivation), "the re-timing's own derivation performs its schedule"
    assert check_schedule(model, schedule).valid
    for wrong in _wrong(schedule.derivation):
        hinted = Schedule(schedule.actions, derivation=wrong)
        assert check_schedule(model, hinted).valid, f"a wrong hint {wrong} made a valid schedule invalid"
    assert not _follows(model, schedule, schedule.derivation[:-1])  # a path cut short reaches no end


@pytest.mark.parametrize("case, i", INVALID, ids=_ids(INVALID))
def test_a_hint_never_makes_an_invalid_schedule_valid(case, i):
    """The derivation of another (valid) schedule of the program given with an invalid one: the verdict and
    its explanation are the search's."""
    if not case.valid:
        pytest.skip("no valid schedule to take a derivation from")
    bad = case.invalid[i]
    model, good = _derived(case, case.valid[0])
    plain = check_schedule(model, to_schedule(bad.schedule))
    for hint in (good.derivation, *_wrong(good.derivation)):
        hinted = to_schedule(bad.schedule)
        hinted.derivation = hint
        result = check_schedule(model, hinted)
        assert not result.valid, f"{bad.why}: valid under the hint {hint}"
        assert (result.kind, result.index, result.reason) == (plain.kind, plain.index, plain.reason)


def test_a_compiled_schedule_carries_its_derivation_and_the_check_follows_it():
    from tgolc.compiler.api import compile_file

    case = BY_ID["coffee"]
    r = compile_file(case.program)
    assert r.check is not None and r.check.valid
    assert r.schedule.derivation is not None
    assert _follows(r.model, r.schedule, r.schedule.derivation)
    assert dataclasses.replace(r.schedule, derivation=None) == r.schedule  # the hint is not part of the schedule
    assert "derivation" not in r.schedule.to_json()


def test_an_error_on_the_hinted_path_changes_no_verdict(monkeypatch):
    """Following a hint may lead into a branch that the search, stopping at its first execution, never
    evaluates, and there the semantics may refuse a construct (ExecutionError): that proves nothing, and the
    search decides (here: an error raised on every hinted path)."""
    from tgolc.compiler.errors import ExecutionError
    from tgolc.runtime import checker

    def explore(sem, deadline=None, record=None, follow=None, hints=None):
        if follow is not None:
            raise ExecutionError("a construct the semantics refuses on this path", None)
        yield from search_explore(sem, deadline, record, follow, hints)

    search_explore = checker.explore
    monkeypatch.setattr(checker, "explore", explore)
    case = BY_ID["coffee"]
    model, schedule = _derived(case, case.valid[0])
    assert check_schedule(model, schedule).valid
    bad = to_schedule(case.invalid[0].schedule)
    bad.derivation = schedule.derivation
    assert not check_schedule(model, bad).valid


# ---------------------------------------------------------------------------------------------- a guided search
# The re-timing's search is guided by the sequence (Semantics.next_given): a choice's alternative whose first
# action cannot be the sequence's next one is not tried, and a pi variable passed to that action takes the
# sequence's object only. Exact: the same executions, so the same times and objective, as the whole search.
def _retimed_both_ways(model, actions):
    from tgolc.compiler.result import Objective
    from tgolc.runtime.retime import retime

    goal = Objective.of_model(model)
    guided, whole = (retime(model, actions, goal, "", guided=g) for g in (True, False))
    _same_retiming(guided, whole, actions)
    if guided is not None:
        assert check_schedule(model, guided.schedule).valid
    return guided


def _same_retiming(guided, whole, actions) -> None:
    assert (guided is None) == (whole is None), actions
    if guided is not None:
        assert guided.schedule.actions == whole.schedule.actions, actions
        assert (guided.objective, guided.attained, guided.bound) == (whole.objective, whole.attained, whole.bound)


SEQUENCES = VALID + INVALID


@pytest.mark.parametrize("case, i", SEQUENCES, ids=[f"{c.id}-{'valid' if (c, i) in VALID else 'invalid'}-{i + 1}"
                                                     for c, i in SEQUENCES])
def test_the_guided_retiming_finds_what_the_whole_search_finds(case, i):
    steps = case.valid[i] if (case, i) in VALID and i < len(case.valid) else case.invalid[i].schedule
    model = load(case.program)
    _retimed_both_ways(model, [(name, tuple(args)) for name, args, _ in steps])


def _tour_model(n: int, program: str):
    from tgolc.benchmarks.tsptw.convert import PROGRAMS, Instance, to_gol
    from tgolc.compiler.api import load_model_text

    dist = tuple(tuple(str(0 if i == j else 1 + (3 * i + 5 * j) % 7) for j in range(n + 1)) for i in range(n + 1))
    windows = (("0", "300"), ("0", "10")) + (("0", "250"),) * (n - 1)  # c1 first, or late
    return load_model_text(to_gol(Instance("tour", dist, windows), PROGRAMS[program]), "tour.gol")


def _tour(order, program: str) -> list:
    """The action sequence of a tour: benchmarks/tsptw's standard domain travels, serves and comes home; the
    compact one visits."""
    out, here = [], "depot"
    for c in [*order, "depot"]:
        if program == "compact":
            out.append(("visit", (here, c)))
        else:
            out.extend([("travel", (here, c))] + ([("serve", (c,))] if c != "depot" else []))
        here = c
    return out if program == "compact" else out + [("home", ())]


@pytest.mark.parametrize("program", ["standard", "compact"])
def test_the_guided_retiming_of_a_tour_tries_only_the_tours_customers(program, monkeypatch):
    """Regression (issue 12): re-timing a TSPTW tour tried, at every step, each customer whose window the test
    admits, each failing one action later, and then the test `all customers visited`: quadratic in the
    customers. Guided by the tour, every order (feasible or not) is timed as by the whole search, with
    fewer transitions than it."""
    from tgolc.compiler.result import Objective
    from tgolc.runtime.retime import retime
    from tgolc.runtime.semantics import Semantics

    n = 10
    model = _tour_model(n, program)
    moves = {True: 0, False: 0}  # the transitions tried, by `guided`
    successors = Semantics.successors
    counting = [True]

    def counted(self, cfg):
        moves[counting[0]] += 1
        return successors(self, cfg)

    monkeypatch.setattr(Semantics, "successors", counted)
    orders = [[f"c{k}" for k in range(1, n + 1)], [f"c{k}" for k in range(n, 0, -1)]]
    timed = []
    for order in orders:
        actions = _tour(order, program)
        found = {}
        for guided in (True, False):
            counting[0] = guided
            found[guided] = retime(model, actions, Objective.of_model(model), "", guided=guided)
        _same_retiming(found[True], found[False], actions)
        timed.append(found[True])
    assert 3 * moves[True] < 2 * moves[False], moves  # unguided, the same number
    monkeypatch.undo()
    assert timed[0] is not None and timed[1] is None  # c1 first, in time; c1 last, late
    assert all(check_schedule(model, r.schedule).valid for r in timed if r is not None)
