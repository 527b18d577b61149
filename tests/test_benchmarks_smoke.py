"""A fast subset of the benchmarks (benchmarks/README.md): statuses and objectives, never times.

Runs `python -m tgolc.benchmarks paper tsptw reference` end to end on the paper's two programs and the
smallest TSPTW instance (Potvin-Bengio rc_206.1, 3 customers), both objectives, and checks the
results against the interpreter and best_known.csv; runs the TSPTW part again on a Dask
LocalCluster with 2 workers and compares it row for row. Also checks the instance converter on
every shipped file and the best-known verdict rules.
"""
from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest
from tgolc.benchmarks import run
from tgolc.benchmarks.report import verdict
from tgolc.benchmarks.suites import DATA
from tgolc.benchmarks.tsptw.convert import parse, to_gol
from tgolc.benchmarks.tsptw.reference_milp import evaluate

SMALL = ["--sets", "solomon_potvin_bengio", "--instances", "rc_206.1.txt", "--time-limit", "60", "--quiet"]


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> dict[str, list[dict]]:
    out = tmp_path_factory.mktemp("bench")
    status = run.main(["paper", "tsptw", "reference", *SMALL, "--out", str(out)])
    return {s: json.loads((out / f"{s}.json").read_text())["rows"] for s in ("paper", "tsptw", "reference")} | \
        {"files": sorted(p.name for p in out.iterdir()), "status": status, "out": str(out)}


def test_the_run_passes(results):
    assert results["status"] == 0


def test_paper_suite_compiler_beats_first_answer(results):
    rows = {(r["program"], r["tool"]): r for r in results["paper"]}
    for prog in ("examples/coffee.gol", "examples/singing.gol"):
        first, every, comp = (rows[prog, t] for t in ("interpreter (first)", "interpreter (all)", "compiler"))
        assert first["status"] == "execution" and first["first_makespan"] == "165"
        assert every["executions"] == 2 and every["exhausted"] and every["best_makespan"] == "155"
        assert comp["status"] == "optimal" and Fraction(comp["objective"]) == 155 and comp["valid"] is True


def test_tsptw_smallest_instance_matches_best_known(results):
    assert {r["objective_kind"] for r in results["tsptw"]} == {"makespan", "travel_time"}
    for r in results["tsptw"] + results["reference"]:
        assert r["status"] == "optimal", r
        assert r["verdict"] == "match", r
    for r in results["tsptw"]:
        assert r["valid"] is True
        assert Fraction(r["objective"]) == Fraction(r["ref_value"])  # the same optimum, exactly


def test_outputs_written(results):
    files = set(results["files"])
    assert {"summary.md", "paper.csv", "tsptw.csv", "reference.json", "tsptw_time.png"} <= files


def test_results_record_no_machine_paths(results):
    """Files are named relative to the data root (or as examples), never by a path of this machine."""
    text = json.dumps([results[s] for s in ("paper", "tsptw", "reference")])
    assert results["out"] not in text and str(DATA) not in text and str(Path.cwd()) not in text
    files = {r["file"] for r in results["tsptw"] + results["reference"]}
    assert files == {"solomon_potvin_bengio/rc_206.1.txt"}
    assert all(not k.startswith("_") for r in results["tsptw"] for k in r)  # the instance text is not recorded
    assert {r["program"] for r in results["paper"]} == {"examples/coffee.gol", "examples/singing.gol"}


def _without_times(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if not (k.endswith("_s") or k.startswith("ratio_"))} for r in rows]


def test_a_dask_cluster_gives_the_local_rows(results, tmp_path):
    """`--scheduler` on a LocalCluster with 2 worker processes: the same rows as the local pool (times aside)."""
    distributed = pytest.importorskip("distributed", reason='Dask is not installed (pip install "tgolc[distributed]")')
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        status = run.main(["tsptw", "reference", *SMALL, "--out", str(tmp_path), "--scheduler", cluster.scheduler_address])
    assert status == 0
    for suite in ("tsptw", "reference"):
        rows = json.loads((tmp_path / f"{suite}.json").read_text())["rows"]
        assert len(rows) == 2
        assert _without_times(rows) == _without_times(results[suite])


def test_converter_reads_every_saved_instance():
    files = [f for f in DATA.glob("*/*") if not f.name.endswith((".md", ".csv")) and not f.name.startswith("best_known")]
    assert len(files) >= 300
    for f in files:
        inst = parse(f)
        assert inst.nodes == len(inst.dist) and all(len(row) == inst.nodes for row in inst.dist)
        assert all(inst.d(i, j) >= 0 for i in range(inst.nodes) for j in range(inst.nodes))


def test_converter_keeps_numbers_exact():
    inst = parse(DATA / "solomon_potvin_bengio" / "rc_206.1.txt")
    text = to_gol(inst)
    assert "dist(depot, c1) = 43.0116;" in text and "window(c3, 33, 273);" in text
    assert evaluate(inst, [0, 3, 1, 2]) == (Fraction("117.8479"), Fraction("117.8479"), True)


def test_verdict_rules():
    assert verdict("optimal", "1178479/10000", "117.85", True) == "match"
    assert verdict("optimal", "378", "378", True) == "match"
    assert verdict("optimal", "379", "378", True).startswith("BUG")  # worse than a known tour
    assert verdict("optimal", "377", "378", True).startswith("BUG")  # below a proven optimum
    assert verdict("optimal", "377", "378", False).startswith("improves")
    assert verdict("feasible", "377", "378", True).startswith("BUG")
    assert verdict("feasible", "400", "378", True) == "worse than best known"
    assert verdict("unknown", None, "378", True) == "no result"


def test_every_pass_the_pass_timer_names_exists():
    """benchmarks/passes.py leaves out a name the code no longer has: a rename must update its list."""
    import importlib

    from tgolc.benchmarks.passes import PASSES
    for module, name in PASSES:
        owner = importlib.import_module(module)
        for part in name.split("."):
            owner = getattr(owner, part)
        assert callable(owner), (module, name)


def test_the_pass_timer_reports_the_passes_of_a_compile():
    from tgolc.benchmarks.passes import table
    lines = table(str(Path(__file__).resolve().parents[1] / "examples" / "coffee.gol"), 1)
    assert lines[0] == "## coffee.gol: optimal 155", lines
    shown = "\n".join(lines)
    for name in ("pipeline.load", "ground.ground", "chains.compress", "encode.Encoder.build", "backend._solve_highs",
                 "pipeline.check"):
        assert f"`{name}`" in shown, shown


def test_the_tables_say_no_milp_for_an_answer_the_exact_search_gave(results):
    """A TSPTW answer proven by the exact search (compiler/backends/milp/labels.py) has no MILP: its row
    records the labels, and the tables say so instead of model sizes."""
    from tgolc.benchmarks.report import paper_md, tsptw_md
    rows = [r for r in results["tsptw"] if r["objective_kind"] == "makespan"]
    assert rows and all(r["variables"] is None and r["labels"] is not None for r in rows)
    table = "\n".join(tsptw_md(results["tsptw"]))
    assert f"no MILP ({rows[0]['labels']} labels)" in table and "None" not in table
    compiled = {"kind": "compile", "program": "p.gol", "tool": "compiler", "status": "optimal", "horizon": 3,
                "objective": "7", "total_s": 0.1, "variables": None, "rows": None, "labels": 12, "valid": True}
    assert "no MILP (12 labels), valid=True" in "\n".join(paper_md([compiled]))
