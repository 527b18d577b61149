"""tgolc stands alone when installed: the wheel holds the examples and the TSPTW data, `tgolc
example` writes a program that runs where it is written, generated instances include their domain
by a relative name, and `tgolc bench` writes under the current directory, never over earlier
results, says when its tasks fail and draws its progress with tqdm."""
from __future__ import annotations

import io
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from tgolc.benchmarks import run
from tgolc.benchmarks.generators.coffee import write as write_coffee
from tgolc.benchmarks.suites import DATA
from tgolc.benchmarks.tsptw.convert import write as write_tsptw
from tgolc.compiler.api import load_model
from tgolc.compiler.cli import main as tgolc

ROOT = Path(__file__).resolve().parent.parent


# ---- what ships
def test_the_wheel_holds_the_examples_and_the_tsptw_data(tmp_path):
    # as a user's `pip install .` does: pip builds the wheel with the build requirements of pyproject.toml
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
                   check=True, capture_output=True, timeout=600)
    (wheel,) = tmp_path.glob("tgolc-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    examples = {f"tgolc/examples/{p.name}" for p in (ROOT / "examples").iterdir() if p.suffix in (".gol", ".txt")}
    assert examples <= names and "tgolc/examples/coffee_observations.txt" in names
    data = {f"tgolc/benchmarks/data/{p.relative_to(DATA.parent).as_posix()}" for p in DATA.rglob("*") if p.is_file()}
    assert len(data) > 330 and data <= names  # instances, best_known.csv, the READMEs with provenance and licences
    assert "tgolc/benchmarks/data/tsptw/README.md" in names


def test_the_shipped_data_is_complete():
    sets = {p.name for p in DATA.iterdir() if p.is_dir()}
    assert sets == set(run.SETS)
    for s in sets:
        assert (DATA / s / "README.md").is_file() and (DATA / s / "best_known.csv").is_file()


# ---- tgolc example
def test_example_list_names_the_programs_and_the_observations(capsys):
    assert tgolc(["example", "--list"]) == 0
    out = capsys.readouterr().out
    assert "coffee.gol" in out and "singing.gol" in out and "coffee_observations.txt" in out


def test_example_writes_a_program_with_its_includes_that_runs_there(tmp_path, capsys):
    assert tgolc(["example", "coffee.gol", "-o", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["coffee.gol", "coffee_domain.gol", "coffee_robot.gol"]
    assert load_model(tmp_path / "coffee.gol").path.endswith("coffee.gol")
    assert tgolc(["example", "singing", "-o", str(tmp_path)]) == 0  # coffee_robot.gol is there already, the same
    assert "unchanged: " in capsys.readouterr().out


def test_example_never_overwrites_without_force(tmp_path, capsys):
    (tmp_path / "coffee_robot.gol").write_text("% mine\n")
    assert tgolc(["example", "singing.gol", "-o", str(tmp_path)]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert (tmp_path / "coffee_robot.gol").read_text() == "% mine\n" and not (tmp_path / "singing.gol").exists()
    assert tgolc(["example", "singing.gol", "-o", str(tmp_path), "--force"]) == 0
    assert (tmp_path / "coffee_robot.gol").read_text() == (ROOT / "examples" / "coffee_robot.gol").read_text()


def test_example_unknown_name_is_a_usage_error(capsys):
    assert tgolc(["example", "nope.gol"]) == 2
    assert "no example named 'nope.gol'" in capsys.readouterr().err


# ---- generated files include their domain by a relative name
def test_generated_coffee_instance_runs_after_its_folder_moves(tmp_path):
    (tmp_path / "a").mkdir()
    path = write_coffee(3, 1, "feasible", tmp_path / "a")
    assert 'include "coffee_people_domain.gol";' in path.read_text()
    moved = shutil.move(str(tmp_path / "a"), str(tmp_path / "b"))
    assert len(load_model(Path(moved) / path.name).actions) > 0


def test_converted_tsptw_instance_runs_after_its_folder_moves(tmp_path):
    (tmp_path / "a").mkdir()
    path = write_tsptw(DATA / "solomon_potvin_bengio" / "rc_206.1.txt", tmp_path / "a")
    assert 'include "tsptw_domain.gol";' in path.read_text()
    moved = shutil.move(str(tmp_path / "a"), str(tmp_path / "b"))
    assert len(load_model(Path(moved) / path.name).actions) > 0


# ---- tgolc bench: where results go, failures, progress
def test_results_go_under_the_current_directory_by_default():
    assert run.out_dir(run.parser().parse_args(["paper"])) == Path("tgolc-bench/paper")
    assert run.out_dir(run.parser().parse_args(["tsptw", "reference", "tsptw"])) == Path("tgolc-bench/tsptw+reference")
    assert run.out_dir(run.parser().parse_args(["paper", "--out", "x"])) == Path("x")


def test_bench_refuses_to_overwrite_results(tmp_path, capsys):
    (tmp_path / "summary.md").write_text("an earlier run\n")
    assert tgolc(["bench", "paper", "--out", str(tmp_path), "--quiet"]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert (tmp_path / "summary.md").read_text() == "an earlier run\n"


def test_bench_workers_and_scheduler_exclude_each_other(tmp_path, capsys):
    assert tgolc(["bench", "paper", "--out", str(tmp_path), "--workers", "2", "--scheduler", "tcp://localhost:1"]) == 2
    assert "choose one" in capsys.readouterr().err


def test_bench_with_missing_data_says_so(tmp_path, capsys):
    assert tgolc(["bench", "tsptw", "--data", str(tmp_path / "nothing"), "--out", str(tmp_path / "out")]) == 2
    assert "best_known.csv is missing" in capsys.readouterr().err


def _broken_data(root: Path) -> Path:
    """A data folder with one instance the converter refuses (a negative travel time) in the subprocess."""
    (root / "dumas").mkdir(parents=True)
    (root / "best_known.csv").write_text("set,instance,customers,objective_kind,best_known_value,proven_optimal\n"
                                         "dumas,bad.txt,1,makespan,10,yes\n")
    (root / "dumas" / "bad.txt").write_text("2\n0 -5\n5 0\n0 100\n0 100\n")
    return root


def test_a_suite_whose_tasks_fail_exits_nonzero_and_says_so(tmp_path, capsys):
    data = _broken_data(tmp_path / "data")
    status = tgolc(["bench", "tsptw", "--data", str(data), "--out", str(tmp_path / "out"), "--quiet", "--no-plots",
                    "--objectives", "makespan"])
    captured = capsys.readouterr()
    assert status == 1
    assert "1 of 1 task(s) failed" in captured.err and "negative number" in captured.err
    summary = (tmp_path / "out" / "summary.md").read_text()
    assert "## Tasks that failed" in summary and "dumas/bad.txt makespan: error" in summary


def test_progress_bars_per_suite_with_rate_and_eta(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    tasks = [{"suite": "paper", "id": f"p{i}", "kind": "interpret"} for i in range(2)] + \
            [{"suite": "tsptw", "id": "t", "kind": "compile"}]
    bars = run.Bars(tasks, enabled=True)
    for t in tasks:
        bars.step({**t, "status": "optimal"})
    bars.close()
    text = stream.getvalue()
    assert "paper" in text and "2/2" in text and "tsptw" in text and "1/1" in text
    assert "task/s" in text or "s/task" in text  # the rate
    assert "<" in text  # elapsed<remaining


def test_progress_is_quiet_when_disabled(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    bars = run.Bars([{"suite": "paper", "id": "p", "kind": "interpret"}], enabled=False)
    bars.step({"suite": "paper", "id": "p", "kind": "interpret", "status": "execution"})
    bars.close()
    assert stream.getvalue() == ""
    assert run.progress_enabled(True, stream) is False  # not a terminal
    assert run.progress_enabled(False, stream) is False


# ---- the README's monitor example reads a file that ships, and prints what the README shows
def test_readme_monitor_example_prints_what_the_readme_shows(tmp_path):
    readme = (ROOT / "README.md").read_text()
    block = readme.split("$ tgolc monitor examples/coffee.gol coffee.json < examples/coffee_observations.txt\n", 1)[1]
    shown = [line for line in block.split("```", 1)[0].splitlines() if line.strip() != "..."]
    schedule = tmp_path / "coffee.json"
    subprocess.run([sys.executable, "-m", "tgolc", "compile", "examples/coffee.gol", "-o", str(schedule)], cwd=ROOT,
                   check=True, capture_output=True, timeout=300)
    with open(ROOT / "examples" / "coffee_observations.txt") as observations:
        p = subprocess.run([sys.executable, "-m", "tgolc", "monitor", "examples/coffee.gol", str(schedule)], cwd=ROOT,
                           stdin=observations, capture_output=True, text=True, timeout=300)
    printed = (p.stdout + p.stderr).splitlines()
    assert p.returncode == 1  # the monitor failed, as the example means it to
    it = iter(printed)
    missing = [line for line in shown if not any(line == out for out in it)]  # in order, gaps allowed
    assert not missing, missing
