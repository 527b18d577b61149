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
    first, first_value = first[len("execution 1:\n"):].rstrip("\n").rsplit("\n", 1)
    second, second_value, best, summary = rest.rstrip("\n").rsplit("\n", 3)
    assert _parse_table(first) == COFFEE_PAPER
    assert _parse_table(second) == COFFEE_SECOND
    assert (first_value, second_value) == ("makespan = 165", "makespan = 155")
    assert best == "best: makespan = 155 (execution 2)"
    assert summary == "2 execution(s)"


def test_interpret_all_reports_the_declared_objective_and_its_best_as_compile_finds_it(tmp_path):
    """Regression (issue 14): `interpret --all` reported the makespan whatever the program declared.
    Each execution reports the declared objective at chooseTimes' times and what its actions allow at best;
    the best of these is the compiler's optimum."""
    path = tmp_path / "late.gol"
    path.write_text("action a(t) poss t >= 1 and t <= 3;\naction b(t) poss t <= now + 4;\n"
                    "fluent done: number { initially 0; = t after b(t); }\nmaximize done;\n"
                    "main { { a(1) | pi x [ ?(x >= 1); a(x) ] }; pi y [ b(y) ] }\n", encoding="utf-8")
    run = run_cli("interpret", path, "--all")
    assert run.status == 0, run
    lines = run.out.splitlines()
    # both branches of the choice give the schedule a(1) b(1): one execution, two derivations, at best
    # the better one's 7 (a(x) with x = 3 lets b wait until 7; a(1) only until 5)
    assert "maximize = 1 at these times; at best 7 for these actions" in lines
    assert lines[-2:] == ["best: maximize = 7 (execution 1)", "1 execution(s) (2 derivations)"]
    docs = [json.loads(line) for line in run_cli("interpret", path, "--all", "--json").out.splitlines()]
    assert [(d["objective"], d["optimum"]) for d in docs] == [
        ({"name": "maximize", "value": "1"}, {"value": "7", "attained": True})]
    compiled = json.loads(run_cli("compile", path, "--json").out)
    assert compiled["status"] == "optimal" and compiled["objective"]["value"] == "7"


def test_interpret_objective_option_replaces_the_declared_one(tmp_path):
    path = tmp_path / "late.gol"
    path.write_text("action a(t) poss t >= 2;\nmaximize now;\nmain { pi x [ a(x) ] }\n", encoding="utf-8")
    run = run_cli("interpret", path, "--objective", "minimize now")
    assert run.status == 0 and run.out.splitlines()[-1] == "minimize = 2", run
    run = run_cli("interpret", path, "--all")
    assert "maximize = 2 at these times; at best unbounded for these actions" in run.out.splitlines(), run
    run = run_cli("interpret", path, "--objective", "maximize nosuch")
    assert run.status == 2 and "nosuch" in run.err, run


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


# ---------------------------------------------------------------------------------------------
# options that keep their word (issue 10, items 5, 8, 9, 10): values refused at parse time, every output
# checked before any work and written atomically, resource errors said plainly
@pytest.mark.parametrize("value", ["-1", "nan", "inf", "1", "2", "lots"])
def test_a_gap_outside_0_to_1_is_refused(value):
    run = run_cli("compile", COFFEE, "--gap", value)
    assert run.status == 2 and "--gap" in run.err, run
    assert "internal error" not in run.err and "Traceback" not in run.err


@pytest.mark.parametrize("command", [("compile", COFFEE), ("interpret", COFFEE), ("monitor", COFFEE, COFFEE)])
@pytest.mark.parametrize("value", ["0", "-2", "nan", "inf", "-inf", "soon"])
def test_a_time_limit_must_be_finite_and_above_zero(command, value):
    run = run_cli(*command, f"--time-limit={value}")
    assert run.status == 2 and "--time-limit" in run.err, run
    assert "internal error" not in run.err


def test_the_options_of_compile_are_honoured(tmp_path):
    run = run_cli("compile", COFFEE, "--time-limit", "60", "--threads", "1", "--gap", "0", "--json")
    doc = json.loads(run.out)
    assert run.status == 0 and doc["status"] == "optimal" and doc["objective"]["value"] == "155", run
    assert run_cli("compile", COFFEE, "--threads", "0").status == 2
    loose = run_cli("compile", COFFEE, "--gap", "0.5", "--json")  # a gap may stop early: never a false optimum
    assert loose.status == 0 and json.loads(loose.out)["status"] in ("optimal", "feasible"), loose


def test_compile_with_scip_finds_the_same_optimum():
    run = run_cli("compile", COFFEE, "--solver", "SCIP")
    assert run.status == 0, run
    assert "optimal: makespan = 155 " in run.out and "checked: valid" in run.out


def _no_compile(monkeypatch):
    """compile_model replaced by a tripwire: a refusal must come before any work."""
    import tgolc.compiler.api as api

    def tripwire(*args, **kwargs):
        raise AssertionError("compiled before refusing the output")
    monkeypatch.setattr(api, "compile_model", tripwire)


def test_o_onto_an_existing_file_is_refused_before_the_solve(monkeypatch, tmp_path):
    out = tmp_path / "s.json"
    out.write_text("precious", encoding="utf-8")
    _no_compile(monkeypatch)
    run = run_cli("compile", COFFEE, "-o", out)
    assert run.status == 2 and "exists" in run.err and "--force" in run.err, run
    assert out.read_text(encoding="utf-8") == "precious"


@pytest.mark.parametrize("option", ["-o", "--emit-model", "--gantt"])
def test_an_output_in_a_missing_directory_is_refused_before_any_work(monkeypatch, tmp_path, option):
    name = {"-o": "s.json", "--emit-model": "m.lp", "--gantt": "g.png"}[option]
    _no_compile(monkeypatch)
    run = run_cli("compile", COFFEE, option, tmp_path / "missing" / name)
    assert run.status == 2 and "does not exist" in run.err, run
    assert "internal error" not in run.err


def test_an_output_that_is_a_directory_is_refused(tmp_path):
    run = run_cli("interpret", COFFEE, "-o", tmp_path)
    assert run.status == 2 and "is a directory" in run.err, run


def test_emit_model_writes_the_model_atomically(tmp_path):
    path = tmp_path / "m.lp"
    run = run_cli("compile", COFFEE, "--emit-model", path)
    assert run.status == 0 and "giveCoffee_sue" in path.read_text(), run
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.lp"]  # no temporary file left behind
    again = run_cli("compile", COFFEE, "--emit-model", path)
    assert again.status == 2 and "exists" in again.err


@pytest.mark.parametrize("solver, name, wrong", [("Z3", "m.smt2", "m.lp"), ("HIGHS", "m.lp", "m.smt2")])
def test_emit_model_writes_the_model_of_the_solver(tmp_path, solver, name, wrong):
    """The MILP as LP/MPS; with --solver Z3 the exact model it solves, as SMT-LIB 2 (.smt2)."""
    refused = run_cli("compile", COFFEE, "--solver", solver, "--emit-model", tmp_path / wrong)
    assert refused.status == 2 and ".smt2" in refused.err and "Traceback" not in refused.err, refused
    path = tmp_path / name
    run = run_cli("compile", COFFEE, "--solver", solver, "--emit-model", path)
    assert run.status == 0, run
    assert ("(declare-const c0 Real)" in path.read_text()) == (solver == "Z3")
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # no temporary file left behind
    again = run_cli("compile", COFFEE, "--solver", solver, "--emit-model", path)
    assert again.status == 2 and "exists" in again.err


def test_a_failed_write_leaves_the_old_file_whole_and_no_temporary(tmp_path):
    from tgolc.compiler.output import atomic_path

    target = tmp_path / "s.json"
    target.write_text("good", encoding="utf-8")
    with pytest.raises(RuntimeError), atomic_path(target, force=True) as tmp:
        tmp.write_text("half a docu", encoding="utf-8")
        raise RuntimeError("killed mid-write")
    assert target.read_text(encoding="utf-8") == "good"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


def test_a_full_disk_is_a_resource_error_not_an_internal_one(monkeypatch, tmp_path):
    import errno
    import os

    import tgolc.compiler.output as output

    def full(path):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(output, "_sync", full)
    out = tmp_path / "s.json"
    out.write_text("good", encoding="utf-8")
    run = run_cli("interpret", COFFEE, "-o", out, "--force")
    assert run.status == 1 and "No space left" in run.err, run
    assert "internal error" not in run.err
    assert out.read_text(encoding="utf-8") == "good"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


def test_a_file_that_appears_meanwhile_is_not_overwritten(tmp_path):
    from tgolc.compiler.errors import OutputError
    from tgolc.compiler.output import atomic_path

    target = tmp_path / "s.json"
    with pytest.raises(OutputError, match="exists"), atomic_path(target, force=False) as tmp:
        tmp.write_text("new", encoding="utf-8")
        target.write_text("someone else's", encoding="utf-8")  # between the check and the rename
    assert target.read_text(encoding="utf-8") == "someone else's"


def test_out_of_memory_is_reported_as_such(monkeypatch):
    import tgolc.compiler.api as api

    def huge(path, objective=None):
        raise MemoryError()
    monkeypatch.setattr(api, "load_program", huge)
    run = run_cli("compile", COFFEE)
    assert run.status == 1 and "out of memory" in run.err, run
    assert "internal error" not in run.err


def test_horizon_is_actions_and_the_model_is_in_steps():
    plain = run_cli("compile", COFFEE)
    assert "model: 7 steps, " in plain.out, plain  # provably bounded: no action limit to state
    bounded = run_cli("compile", COFFEE, "--horizon", "9")
    assert bounded.status == 1 and "at most 9 actions" in bounded.out, bounded
    assert "model: 9 steps (at most 9 actions), " in bounded.out
    doc = json.loads(run_cli("compile", COFFEE, "--horizon", "30", "--json").out)
    assert doc["horizon_actions"] == 30 and doc["model"]["steps"] == 30 and "horizon" not in doc
    doc = json.loads(run_cli("compile", COFFEE, "--json").out)
    assert doc["horizon_actions"] is None and doc["model"]["steps"] == 7


def test_a_compile_parses_and_resolves_the_program_once(monkeypatch):
    """`compile --objective EXPR --slack --times latest`: the file is parsed once and the program resolved once
    (the objective's text is resolved with it), not again for the objective, nor for --times and --slack."""
    from tgolc.compiler.frontend import parser
    from tgolc.compiler.semantics import resolve

    parsed: list[str] = []
    resolved: list[str] = []
    parse_text, run = parser.parse_text, resolve._Resolver.run

    def counting_parse(file):
        parsed.append(file.path)
        return parse_text(file)

    def counting_run(self, decls):
        resolved.append(self.path)
        return run(self, decls)

    monkeypatch.setattr(parser, "parse_text", counting_parse)
    monkeypatch.setattr(resolve._Resolver, "run", counting_run)
    r = run_cli("compile", COFFEE, "--objective", "minimize now", "--slack", "--times", "latest")
    assert r.status == 0 and "optimal: minimize = 155" in r.out and "slack" in r.out, r
    assert parsed.count(str(COFFEE)) == 1, parsed
    assert len(resolved) == 1, resolved


def test_a_command_runs_with_the_collectors_thresholds_raised_and_restores_them(monkeypatch):
    """Regression (issue 12): with the collector's default thresholds a large compile spent a tenth of its
    CPU time traversing the objects grounding keeps alive. The command raises them for its run, and leaves
    an in-process caller's as they were."""
    import gc

    import tgolc.compiler.api as api
    from tgolc.compiler.pipeline import COLLECTOR_THRESHOLDS as GC_THRESHOLDS

    seen = []

    def compile_model(*args, **kwargs):
        seen.append(gc.get_threshold())
        raise AssertionError("stop here")
    monkeypatch.setattr(api, "compile_model", compile_model)
    before = gc.get_threshold()
    run_cli("compile", BY_ID["coffee"].program)
    assert seen == [GC_THRESHOLDS] and GC_THRESHOLDS[0] > before[0]
    assert gc.get_threshold() == before


def test_the_process_entry_keeps_the_raised_thresholds_and_freezes_the_heap(monkeypatch):
    """`tgolc` and `python -m tgolc` run cli.run: main's status, with the collector's thresholds raised
    for the whole process (not put back at the end: that made the next allocation collect) and gc.freeze
    before the exit; main itself, which tests call, puts the thresholds back and freezes nothing."""
    import gc
    import tomllib

    from tgolc.compiler import cli
    from tgolc.compiler.pipeline import COLLECTOR_THRESHOLDS

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["scripts"]
    assert scripts["tgolc"] == "tgolc.compiler.cli:run"
    assert "from tgolc.compiler.cli import run\n\nrun()" in (ROOT / "tgolc" / "__main__.py").read_text(encoding="utf-8")
    calls = []
    monkeypatch.setattr(cli, "main", lambda: calls.append(("main", gc.get_threshold())) or 3)
    monkeypatch.setattr(gc, "freeze", lambda: calls.append(("freeze", gc.get_threshold())))
    before = gc.get_threshold()
    try:
        with pytest.raises(SystemExit) as exit_:
            cli.run()
    finally:
        gc.set_threshold(*before)
    assert exit_.value.code == 3
    assert calls == [("main", COLLECTOR_THRESHOLDS), ("freeze", COLLECTOR_THRESHOLDS)]
