"""The `tgolc` command line: interpret (table, --all, --json, -o, bounds) and check."""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from tests.cases import BY_ID, COFFEE_PAPER, COFFEE_SECOND
from tests.support import ROOT, TGOLC, copy_examples, run_cli

COFFEE = ROOT / "examples" / "coffee.gol"


def _table(steps) -> str:
    width = max([len(t) for _, _, t in steps] + [4])
    lines = [f"{'step':>4}  {'time':>{width}}  action"]
    for i, (name, args, t) in enumerate(steps, 1):
        lines.append(f"{i:>4}  {t:>{width}}  {name}{'(' + ', '.join(args) + ')' if args else ''}")
    return "\n".join(lines)


def _parse_table(text: str) -> list:
    lines = text.strip("\n").splitlines()
    assert lines[0].split() == ["step", "time", "action"]
    steps = []
    for i, line in enumerate(lines[1:], 1):
        number, t, action = line.split(None, 2)
        assert int(number) == i
        name, _, rest = action.partition("(")
        args = tuple(a.strip() for a in _split_args(rest[:-1])) if rest else ()
        steps.append((name, args, t))
    return steps


def _split_args(text: str) -> list[str]:
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
            continue
        depth += ch == "("
        depth -= ch == ")"
        cur += ch
    return out + [cur]


@pytest.fixture(scope="module")
def coffee_default():
    return run_cli("interpret", COFFEE)


@pytest.fixture(scope="module")
def coffee_all():
    return run_cli("interpret", COFFEE, "--all")


@pytest.fixture(scope="module")
def coffee_all_json():
    return run_cli("interpret", COFFEE, "--all", "--json")


@pytest.fixture
def examples(tmp_path):
    return copy_examples(tmp_path)


# ---------------------------------------------------------------------------------------------- interpret
def test_interpret_prints_the_papers_schedule_as_a_table(coffee_default):
    assert coffee_default.status == 0
    assert coffee_default.err == ""
    assert coffee_default.out == _table(COFFEE_PAPER) + "\n"
    assert _parse_table(coffee_default.out) == COFFEE_PAPER
    lines = coffee_default.out.splitlines()
    assert lines[1] == "   1    80  pickupCoffee"
    assert lines[2] == "   2    80  startGo(cm, office(joe))"
    assert lines[-1] == "  22   165  giveCoffee(mary)"


def test_interpret_all_prints_every_execution(coffee_all):
    assert coffee_all.status == 0
    blocks = coffee_all.out.split("execution 2:\n")
    assert len(blocks) == 2
    first, rest = blocks
    assert first.startswith("execution 1:\n")
    second, summary = rest.rsplit("\n", 2)[0], rest.rstrip("\n").rsplit("\n", 1)[1]
    assert _parse_table(first[len("execution 1:\n"):]) == COFFEE_PAPER
    assert _parse_table(second) == COFFEE_SECOND
    assert summary == "2 execution(s)"


def test_interpret_json_is_one_schedule_document(tmp_path):
    run = run_cli("interpret", BY_ID["real_pi"].program, "--json")
    assert run.status == 0
    lines = run.out.splitlines()
    assert len(lines) == 1
    doc = json.loads(lines[0])
    assert doc["format"] == "tgolc-schedule/1" and doc["status"] == "execution"
    assert doc["actions"] == [{"name": "load", "args": [], "time": "7/3"}, {"name": "ship", "args": [], "time": "6"}]
    assert doc["objective"] == {"name": "makespan", "value": "6"}


def test_interpret_all_json_is_one_object_per_line(coffee_all_json):
    assert coffee_all_json.status == 0
    lines = coffee_all_json.out.splitlines()
    assert len(lines) == 2
    docs = [json.loads(line) for line in lines]
    assert all(isinstance(d, dict) and d["format"] == "tgolc-schedule/1" for d in docs)
    assert [d["objective"]["value"] for d in docs] == ["165", "155"]
    assert [[(a["name"], tuple(a["args"]), a["time"]) for a in d["actions"]] for d in docs] == [COFFEE_PAPER, COFFEE_SECOND]
    assert "step" not in coffee_all_json.out  # no human table mixed into the JSON


def test_json_output_checks_valid(coffee_all_json, tmp_path):
    path = tmp_path / "all.json"
    path.write_text(coffee_all_json.out, encoding="utf-8")
    run = run_cli("check", COFFEE, path)  # the first document of an --all file
    assert run.status == 0
    assert run.out.strip() == "valid: the schedule is an execution of the program"


def test_output_file_is_written(examples, tmp_path):
    out = tmp_path / "schedule.json"
    run = run_cli("interpret", examples / "coffee.gol", "-o", out)
    assert run.status == 0
    assert _parse_table(run.out) == COFFEE_PAPER  # the table is still shown
    doc = json.loads(out.read_text(encoding="utf-8"))
    assert [(a["name"], tuple(a["args"]), a["time"]) for a in doc["actions"]] == COFFEE_PAPER
    assert run_cli("check", examples / "coffee.gol", out).status == 0


def test_output_file_is_not_overwritten_without_force(examples, tmp_path):
    out = tmp_path / "schedule.json"
    out.write_text("precious", encoding="utf-8")
    run = run_cli("interpret", examples / "coffee.gol", "-o", out)
    assert run.status == 2
    assert "exists" in run.err and "--force" in run.err
    assert out.read_text(encoding="utf-8") == "precious"
    forced = run_cli("interpret", examples / "coffee.gol", "-o", out, "--force")
    assert forced.status == 0
    assert json.loads(out.read_text(encoding="utf-8"))["format"] == "tgolc-schedule/1"


def test_output_never_overwrites_the_program(examples):
    program = examples / "coffee.gol"
    before = program.read_bytes()
    run = run_cli("interpret", program, "-o", program, "--force")
    assert run.status == 2
    assert "refusing" in run.err
    assert program.read_bytes() == before


def test_json_and_output_are_exclusive(tmp_path):
    run = run_cli("interpret", COFFEE, "--json", "-o", tmp_path / "x.json")
    assert run.status == 2
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("value", ["0", "-3", "many"])
def test_max_steps_must_be_a_positive_number(value):
    run = run_cli("interpret", COFFEE, "--max-steps", value)
    assert run.status == 2
    assert "--max-steps" in run.err


def test_no_execution_exit_status_and_message():
    run = run_cli("interpret", BY_ID["no_execution"].program)
    assert run.status == 1
    assert run.out.splitlines()[0] == "no execution: the program cannot be executed from the initial situation"
    assert "the deepest point reached, after 1 action (work(t1))" in run.out  # tests/test_interpreter.py: more
    quiet = run_cli("interpret", BY_ID["no_execution"].program, "--json")
    assert quiet.status == 1 and json.loads(quiet.out)["status"] == "no-execution"
    assert "actions" not in json.loads(quiet.out)  # a status, not a schedule
    assert "no execution" in quiet.err


def test_max_steps_cut_is_reported_and_is_not_no_execution(tmp_path):
    path = tmp_path / "loop.gol"
    path.write_text("action a(t);\nmain { while true do a(now) endwhile }\n", encoding="utf-8")
    run = run_cli("interpret", path, "--max-steps", "30")
    assert run.status == 1
    assert "no execution:" not in run.out + run.err
    assert "cut by its bounds" in run.err and "--max-steps 30" in run.err


def test_max_steps_cut_with_executions_found():
    run = run_cli("interpret", BY_ID["star"].program, "--all", "--max-steps", "4")
    assert run.status == 0
    assert run.out.count("execution ") == 2  # "execution 1:", "execution 2:"; no count line: there may be more
    assert "execution(s)" not in run.out
    assert "there may be more executions" in run.err


def test_time_limit_is_reported(tmp_path):
    path = tmp_path / "loop.gol"
    path.write_text("action a(t);\nmain { while true do a(now) endwhile }\n", encoding="utf-8")
    run = run_cli("interpret", path, "--max-steps", "1000000", "--time-limit", "0.3")
    assert run.status == 1
    assert "time limit" in run.err


def test_strict_inequality_note_is_printed():
    run = run_cli("interpret", BY_ID["strict"].program)
    assert run.status == 0
    assert "note: action 1 (a): the infimum 2 of its time is not attained" in run.out


# ---------------------------------------------------------------------------------------------- check
def _schedule_file(tmp_path, steps, name="s.json") -> Path:
    doc = {"format": "tgolc-schedule/1", "actions": [{"name": n, "args": list(a), "time": t} for n, a, t in steps]}
    path = tmp_path / name
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


def test_check_valid_exit_0(tmp_path):
    run = run_cli("check", COFFEE, _schedule_file(tmp_path, COFFEE_SECOND))
    assert run.status == 0
    assert run.out.strip() == "valid: the schedule is an execution of the program"


def test_check_invalid_exit_1(tmp_path):
    bad = BY_ID["coffee"].invalid[0]
    run = run_cli("check", COFFEE, _schedule_file(tmp_path, bad.schedule))
    assert run.status == 1
    assert run.out.startswith(f"invalid at action {bad.index} (endGo(cm, office(joe), 91)): ")
    assert "coffee_domain.gol" in run.out  # where in the program the constraint comes from


def test_check_unfinished_exit_1(tmp_path):
    run = run_cli("check", COFFEE, _schedule_file(tmp_path, COFFEE_PAPER[:-1]))
    assert run.status == 1
    assert run.out.startswith("invalid at the end of the schedule: ")


@pytest.mark.parametrize("text", ["", "{", "[]", '{"format": "other", "actions": []}'])
def test_check_malformed_schedule_exit_2(tmp_path, text):
    path = tmp_path / "s.json"
    path.write_text(text, encoding="utf-8")
    run = run_cli("check", COFFEE, path)
    assert run.status == 2
    assert run.err.startswith("tgolc: schedule error: ")
    assert "Traceback" not in run.err


def test_check_missing_schedule_exit_2(tmp_path):
    run = run_cli("check", COFFEE, tmp_path / "absent.json")
    assert run.status == 2
    assert "cannot read schedule" in run.err


# ---------------------------------------------------------------------------------------------- the installed command
def test_installed_command_end_to_end(tmp_path):
    out = tmp_path / "s.json"
    done = subprocess.run([str(TGOLC), "interpret", str(COFFEE), "-o", str(out)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert _parse_table(done.stdout) == COFFEE_PAPER
    checked = subprocess.run([str(TGOLC), "check", str(COFFEE), str(out)], capture_output=True, text=True, timeout=120)
    assert checked.returncode == 0
    assert checked.stdout.strip() == "valid: the schedule is an execution of the program"


# ---------------------------------------------------------------------------------------------
# `tgolc compile`: the status is printed once (regression: "infeasible: infeasible: the program has no execution
# ...", the message of compiler/api.py already starts with its status)
@pytest.mark.parametrize("program, line", [
    # provably bounded, no time assignment fits: the MILP says so
    ("action a(t);\naction b(t);\nmain { pi x { ?(x >= 5); a(x) }; pi y { ?(y <= 3); b(y) } }\n",
     "infeasible: the program has no execution (its executions are provably bounded, and none fits)"),
    # no path of the control graph ends: refused before solving
    ("action a(t);\nmain { ?(false); a(1) }\n", "infeasible: no execution: the program can never finish"),
])
def test_compile_prints_the_status_once(tmp_path, program, line):
    path = tmp_path / "none.gol"
    path.write_text(program, encoding="utf-8")
    run = run_cli("compile", path)
    assert run.status == 1, run
    first = run.out.splitlines()[0]
    assert first.startswith(line) and first.count("infeasible") == 1, run.out


def test_status_line_adds_the_status_only_when_the_message_lacks_it():
    from tgolc.compiler.commands import status_line

    assert status_line("infeasible", "infeasible: no way") == "infeasible: no way"
    assert status_line("unknown", "unknown: the time limit was reached") == "unknown: the time limit was reached"
    assert status_line("infeasible", "no execution within horizon 3") == "infeasible: no execution within horizon 3"
    assert status_line("optimal", "optimal among executions of at most 3 actions").startswith("optimal among")
