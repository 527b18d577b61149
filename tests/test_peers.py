"""The benchmark peers (benchmarks/peers/): the coffee-instance translator, the skip paths when
swipl or OR-Tools is missing, the guard that tgolc never imports OR-Tools, the answer comparison,
and, when swipl is installed, the Prolog port's first answers against the paper and tgolc."""
from __future__ import annotations

import ast
import math
import shutil
from fractions import Fraction
from pathlib import Path

import pytest
from tgolc.benchmarks.generators.coffee import write as write_instance
from tgolc.benchmarks.peers import coffee_facts, cpsat_tsptw, interpreters, tsptw
from tgolc.benchmarks.peers.common import Timed
from tgolc.benchmarks.peers.interpreters import Answer, Row, Step, difference, first_answers, read_prolog
from tgolc.compiler.errors import UsageError

ROOT = Path(__file__).resolve().parent.parent
PROLOG = ROOT / "benchmarks" / "peers" / "prolog"
needs_swipl = pytest.mark.skipif(shutil.which("swipl") is None, reason="swipl not installed (swi-prolog-nox)")

# The paper's printed answer (Section 6.1) to do(deliverCoffee(1), s0, S), chooseTimes(S), oldest first.
PAPER_ANSWER = [
    ("pickupCoffee", (), 80), ("startGo", ("cm", "office(joe)"), 80), ("endGo", ("cm", "office(joe)"), 90),
    ("giveCoffee", ("joe",), 90), ("startGo", ("office(joe)", "cm"), 90), ("endGo", ("office(joe)", "cm"), 100),
    ("pickupCoffee", (), 100), ("startGo", ("cm", "office(bill)"), 100), ("endGo", ("cm", "office(bill)"), 108),
    ("giveCoffee", ("bill",), 108), ("startGo", ("office(bill)", "cm"), 108),
    ("endGo", ("office(bill)", "cm"), 116), ("pickupCoffee", (), 125), ("startGo", ("cm", "office(sue)"), 125),
    ("endGo", ("cm", "office(sue)"), 140), ("giveCoffee", ("sue",), 140), ("startGo", ("office(sue)", "cm"), 140),
    ("endGo", ("office(sue)", "cm"), 155), ("pickupCoffee", (), 155), ("startGo", ("cm", "office(mary)"), 155),
    ("endGo", ("cm", "office(mary)"), 165), ("giveCoffee", ("mary",), 165),
]


def _clauses(text: str) -> list[str]:
    """The fact lines of a Prolog file, without comments, directives and blanks, one clause each."""
    out = []
    for line in text.splitlines():
        line = line.split("%", 1)[0].strip()
        if line and not line.startswith(("/*", ":-")):
            out += [c.strip() + "." for c in line.split(".") if c.strip()]
    return out


# ---- the translator
def test_the_paper_instance_translates_to_the_printed_initial_situation():
    got = _clauses(coffee_facts.facts(ROOT / "examples" / "coffee.gol"))
    printed = _clauses((PROLOG / "paper_coffee.pl").read_text())
    assert got == printed + ["golog_main(deliverCoffee(1))."]


def test_a_generated_instance_keeps_its_fact_order(tmp_path):
    gol = write_instance(6, 3, "feasible", tmp_path)
    text = gol.read_text()
    wants = [l.removesuffix(";") + "." for l in text.splitlines() if l.startswith("wantsCoffee(")]
    got = _clauses(coffee_facts.facts(gol))
    assert [c for c in got if c.startswith("wantsCoffee(")] == wants
    assert sum(c.startswith("travelTime0(cm, office(p") for c in got) == 6
    assert got[:2] == ["robotLocation(cm, s0).", "start(s0, 0)."]


def test_numbers_and_names_that_prolog_would_misread():
    assert coffee_facts.prolog_number(Fraction(3, 2)) == "(3/2)"
    assert coffee_facts.prolog_number(Fraction(-7)) == "-7"
    assert coffee_facts.prolog_atom("sue") == "sue"
    assert coffee_facts.prolog_atom("Sue") == "'Sue'"  # a capital would make a Prolog variable
    assert coffee_facts.prolog_atom("it's") == "'it\\'s'"


def _write_instance(tmp_path, body: str) -> Path:
    shutil.copy(ROOT / "examples" / "coffee_domain.gol", tmp_path / "coffee_domain.gol")
    path = tmp_path / "inst.gol"
    path.write_text(f'include "coffee_domain.gol";\ninitially start = 1/2;\n{body}\nmain {{ deliverCoffee(1) }}\n')
    return path


def test_fractions_reach_the_facts_exactly(tmp_path):
    path = _write_instance(tmp_path, "wantsCoffee(ann, 5/2, 30);\ntravelTime(cm, office(ann)) = 3/4;")
    assert _clauses(coffee_facts.facts(path))[1:4] == [
        "start(s0, (1/2)).", "wantsCoffee(ann, (5/2), 30).", "travelTime0(cm, office(ann), (3/4))."]


def test_other_programs_are_refused_at_their_place(tmp_path):
    other = tmp_path / "tour.gol"
    other.write_text('include "tsptw_domain.gol";\nmain { visitAll }\n')
    with pytest.raises(UsageError, match="not the coffee robot's domain"):
        coffee_facts.facts(other)
    with pytest.raises(UsageError, match="not part of a coffee instance's data"):
        coffee_facts.facts(ROOT / "examples" / "coffee_robot.gol")  # the domain itself, not an instance
    path = _write_instance(tmp_path, "wantsCoffee(ann, 5, 30);\nlikes(ann) = 3;")
    with pytest.raises(UsageError) as e:
        coffee_facts.facts(path)
    assert e.value.span is not None and e.value.span.location.endswith(":4:1")


def test_the_translator_command_never_overwrites_without_force(tmp_path, capsys):
    out = tmp_path / "facts.pl"
    out.write_text("keep")
    assert coffee_facts.main([str(ROOT / "examples" / "coffee.gol"), "-o", str(out)]) == 2
    assert out.read_text() == "keep" and "refusing to overwrite" in capsys.readouterr().err
    assert coffee_facts.main([str(ROOT / "examples" / "coffee.gol"), "-o", str(out), "--force"]) == 0
    assert "wantsCoffee(sue, 140, 160)." in out.read_text()


# ---- comparing first answers
def test_answers_differ_by_action_argument_or_time():
    a = (Step("pickupCoffee", (), Fraction(80)), Step("giveCoffee", ("joe",), Fraction(90)))
    assert difference(a, (Step("pickupCoffee", (), 80.0), Step("giveCoffee", ("joe",), 90.0000000001))) is None
    assert "step 2" in difference(a, (a[0], Step("giveCoffee", ("bill",), 90.0)))
    assert "time" in difference(a, (a[0], Step("giveCoffee", ("joe",), 91.0)))
    assert "2 actions against 1" == difference(a, a[:1])
    assert difference(None, None) is None and "only tgolc" in difference(a, None)


def test_the_harness_output_is_read_back():
    out = "action\tpickupCoffee\t80.0\naction\tstartGo\tcm\toffice(joe)\t80.0\nanswer\tyes\nseconds\t0.01\n"
    ans = read_prolog(Timed(0.5, 0, out, ""))
    assert ans.steps == (Step("pickupCoffee", (), 80.0), Step("startGo", ("cm", "office(joe)"), 80.0))
    assert read_prolog(Timed(0.5, 0, "answer\tnone\nseconds\t0.01\n", "")).steps is None
    assert read_prolog(Timed(0.5, 1, "", "ERROR: boom")).error.startswith("swipl exited 1")
    assert math.isinf(read_prolog(Timed(9.0, None, "", "")).seconds)


def test_a_timeout_gives_a_lower_bound_on_the_ratio():
    done, killed = Answer((), 2.0), Answer(None, math.inf)
    assert Row(8, 1, Answer((), 6.0), done, 60).ratio == (3.0, False)
    assert Row(8, 1, killed, done, 60).ratio == (30.0, True)
    assert Row(8, 1, done, killed, 60).ratio == (None, False)
    assert interpreters.median_ratio([Row(8, 1, killed, done, 60), Row(8, 2, Answer((), 6.0), done, 60)]) == (16.5, True)


# ---- the skip paths
def test_without_swipl_the_interpreter_peer_skips(monkeypatch, capsys):
    monkeypatch.setattr(interpreters, "swipl", lambda: None)
    assert interpreters.main(["--sizes", "8", "--seeds", "1"]) == 0
    assert "swipl is not installed" in capsys.readouterr().out


def test_without_ortools_the_cpsat_peer_skips(monkeypatch, capsys):
    monkeypatch.setattr(tsptw, "ortools_python", lambda option: None)
    assert tsptw.main([]) == 0
    assert "skipping the CP-SAT peer" in capsys.readouterr().out


def test_repeated_runs_report_the_run_of_median_seconds():
    runs = [tsptw.Outcome("optimal", "523", s) for s in (9.0, 3.0, 5.0)]
    assert tsptw._median_run(runs).seconds == 5.0
    killed = [tsptw.Outcome("optimal", "523", 4.0), tsptw._killed()]  # even count: the lower one
    assert tsptw._median_run(killed).seconds == 4.0
    assert tsptw._median_run([tsptw._killed(), *killed]).status == "timeout"


def test_named_samples_are_instances_of_the_data():
    """--sample issue12: ten instances with a makespan row in best_known.csv, across Dumas n20-n60,
    Solomon-Potvin-Bengio rc2 and Gendreau; --instances and --sample exclude each other."""
    data = tsptw.data_dir(None)
    files = tsptw.select(data, tsptw.instances(tsptw.parser().parse_args(["--sample", "issue12"])))
    assert len(files) == 10 and {f.parent.name for f in files} == {"dumas", "solomon_potvin_bengio", "gendreau"}
    assert {tsptw.parse(f).customers for f in files if f.parent.name == "dumas"} == {20, 40, 60}
    assert tsptw.instances(tsptw.parser().parse_args([])) == tsptw.DEFAULT_INSTANCES
    with pytest.raises(SystemExit):
        tsptw.parser().parse_args(["--sample", "issue12", "--instances", "dumas/n20w20.001.txt"])


def test_tsptw_data_must_be_found(tmp_path):
    with pytest.raises(UsageError, match="no best_known.csv"):
        tsptw.data_dir(str(tmp_path))


# ---- OR-Tools stays out of tgolc
def _imported(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
        elif isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
    return names


def test_no_module_of_the_compiler_or_runtime_imports_ortools():
    files = [p for folder in ("compiler", "runtime", "tgolc") for p in (ROOT / folder).rglob("*.py")]
    assert files
    assert [str(p.relative_to(ROOT)) for p in files if "ortools" in _imported(p)] == []


def test_the_cpsat_peer_stands_alone():
    """It runs in a Python that has OR-Tools but not tgolc: the standard library and ortools only."""
    assert _imported(ROOT / "benchmarks" / "peers" / "cpsat_tsptw.py") <= {
        "__future__", "argparse", "json", "os", "sys", "time", "fractions", "pathlib", "ortools"}


def test_the_cpsat_peer_reads_and_evaluates_exactly(tmp_path):
    inst = tmp_path / "tiny.txt"
    # depot [0, 100], c1 [0, 6], c2 [8, 50]; d includes the service time, so it need not be symmetric
    inst.write_text("3\n0 5.5 3\n6 0 2.25\n7 3 0\n0 100\n0 6\n8 50\n# comment\n")
    d, windows = cpsat_tsptw.read_instance(inst)
    assert cpsat_tsptw.scale_of(d, windows) == 100
    assert cpsat_tsptw.evaluate([0, 1, 2], d, windows) == 15  # c1 at 5.5, c2 at 7.75, waits until 8, home 15
    assert cpsat_tsptw.evaluate([0, 2, 1], d, windows) is None  # c2 at 3, waits until 8; c1 at 11 > 6


# ---- the Prolog port itself (needs swipl)
@needs_swipl
def test_the_prolog_port_prints_the_papers_answer_and_tgolcs(tmp_path):
    tg, pl = first_answers(ROOT / "examples" / "coffee.gol", PROLOG / "paper_coffee.pl", timeout=120)
    assert pl.error is None and tg.error is None
    assert [(s.name, s.args, s.time) for s in pl.steps] == PAPER_ANSWER
    assert difference(tg.steps, pl.steps) is None


@needs_swipl
def test_both_interpreters_agree_on_a_generated_instance(tmp_path):
    gol = write_instance(5, 2, "feasible", tmp_path)
    pl = tmp_path / "facts.pl"
    pl.write_text(coffee_facts.facts(gol))
    tg, pro = first_answers(gol, pl, timeout=120, prolog_first=True)
    assert tg.steps is not None and len(tg.steps) == 5 * 6 - 2
    assert difference(tg.steps, pro.steps) is None


def test_tsptw_ratios_compare_proven_optima_only():
    opt, unk = tsptw.Outcome("optimal", "523", 50.0, 0.3), tsptw.Outcome("unknown", None, 80.0, 0.3)
    cp = tsptw.Outcome("optimal", "523", 2.5)
    assert tsptw.Row("dumas", "n40w20.001.txt", 40, "523", True, opt, cp).ratio == 20.0
    assert tsptw.Row("dumas", "n40w60.001.txt", 40, "535", True, unk, cp).ratio is None
    assert tsptw._value(tsptw.Outcome("optimal", "1178479/10000", 1.0)) == "117.8479"
    assert tsptw._value(tsptw.Outcome("optimal", "1/3", 1.0)) == "1/3"


def test_tsptw_rows_give_the_ratio_of_cpu_seconds_too():
    """CP-SAT's workers use both cores: the report gives the ratio of CPU seconds next to the wall ratio."""
    tg = tsptw.Outcome("optimal", "523", 6.0, 0.3, cpu=5.0)
    cp = tsptw.Outcome("optimal", "523", 1.5, cpu=2.5)
    row = tsptw.Row("dumas", "n40w20.001.txt", 40, "523", True, tg, cp)
    assert row.ratio == 4.0 and row.cpu_ratio == 2.0
    text = tsptw.report([row], 60.0, "### t")
    assert "ratio in CPU s" in text and "| 4.0x | 2.0x |" in text
    assert tsptw.Row("dumas", "n40w20.001.txt", 40, "523", True, tsptw.Outcome("optimal", "523", 6.0), cp).cpu_ratio is None


def test_run_timed_measures_cpu_seconds_with_bytecode_caches_allowed(monkeypatch):
    import sys

    from tgolc.benchmarks.peers.common import run_timed
    monkeypatch.setenv("PYTHONDONTWRITEBYTECODE", "1")
    t = run_timed([sys.executable, "-c", "import os, sys; sum(range(10**6)); print(os.environ.get('PYTHONDONTWRITEBYTECODE'))"], 60)
    assert t.returncode == 0 and t.stdout.strip() == "None"
    assert t.cpu is not None and 0 < t.cpu
