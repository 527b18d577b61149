"""Gantt charts: what they show (runtime/gantt.py, from the reference semantics) and the files
they are drawn to (runtime/plot.py, matplotlib), from the API, `tgolc plot` and `compile --gantt`."""
from __future__ import annotations

import subprocess
import sys

import pytest
from tgolc.compiler.api import load_model
from tgolc.runtime.gantt import chart, window_relations
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.plot import render

from tests.support import ROOT, run_cli

COFFEE = ROOT / "examples" / "coffee.gol"
SINGING = ROOT / "examples" / "singing.gol"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def coffee():
    model = load_model(COFFEE)
    return model, interpret(model, all=True).executions[1].schedule


def rows_by_label(c):
    return {r.label: r for r in c.rows}


def test_one_row_per_changing_fluent(coffee):
    c = chart(*coffee)
    labels = [r.label for r in c.rows]
    assert labels[0] == "robotLocation"
    assert {f"hasCoffee({p})" for p in ("joe", "bill", "mary", "sue")} <= set(labels)
    assert "going(cm, office(joe))" in labels and "holdingCoffee" in labels
    assert "going(office(sue), cm)" not in labels  # the robot never comes back from sue: no change, no row
    assert len(labels) == 1 + 4 + 7 + 1


def test_processes_run_from_the_action_that_starts_them_to_the_one_that_ends_them(coffee):
    rows = rows_by_label(chart(*coffee))
    [bar] = rows["going(cm, office(joe))"].bars
    assert (bar.start, bar.end, bar.open_end) == (80, 90, False)
    assert [(b.start, b.end) for b in rows["holdingCoffee"].bars] == [(80, 90), (100, 108), (120, 130), (140, 155)]
    [served] = rows["hasCoffee(sue)"].bars
    assert served.start == 155 and served.open_end


def test_a_functional_fluent_is_a_row_of_values(coffee):
    row = rows_by_label(chart(*coffee))["robotLocation"]
    assert [b.text for b in row.bars] == ["cm", "office(joe)", "cm", "office(bill)", "cm", "office(mary)", "cm", "office(sue)"]
    assert (row.bars[1].start, row.bars[1].end) == (90, 100)


def test_windows_come_from_relations_whose_numbers_bound_times(coffee):
    model, _ = coffee
    [wr] = window_relations(model)
    assert wr.relation.name == "wantsCoffee" and wr.lower == {1} and wr.upper == {2}


def test_windows_are_shaded_on_the_rows_of_their_objects(coffee):
    c = chart(*coffee)
    shaded = {(c.rows[b.row].label, b.lo, b.hi, b.text) for b in c.bands}
    assert shaded == {("hasCoffee(sue)", 140, 160, "wantsCoffee(sue, 140, 160)"),
                      ("hasCoffee(mary)", 130, 170, "wantsCoffee(mary, 130, 170)"),
                      ("hasCoffee(bill)", 100, 110, "wantsCoffee(bill, 100, 110)"),
                      ("hasCoffee(joe)", 90, 100, "wantsCoffee(joe, 90, 100)")}


def test_markers_are_the_actions(coffee):
    model, schedule = coffee
    c = chart(model, schedule)
    assert [(m.time, m.text) for m in c.markers][:2] == [(80, "pickupCoffee"), (80, "startGo(cm, office(joe))")]
    assert len(c.markers) == len(schedule.actions)


def test_singing_is_a_process_beside_going():
    model = load_model(SINGING)
    c = chart(model, interpret(model).executions[0].schedule)
    rows = rows_by_label(c)
    assert rows["singing"].kind == "process"
    assert rows["singing"].bars[0].start == 80


def test_a_window_without_a_fluent_row_gets_its_own_row(tmp_path):
    prog = tmp_path / "w.gol"
    prog.write_text("sort P = {a}; relation due(P, number); due(a, 7);\n"
                    "action go(p: P, t);\nmain { pi p: P, d, t [ ?(due(p, d) and t <= d); go(p, t) ] }\n")
    model = load_model(prog)
    c = chart(model, interpret(model).executions[0].schedule)
    assert [(c.rows[b.row].label, b.lo, b.hi) for b in c.bands] == [("due(a)", None, 7)]


# ---------------------------------------------------------------------------------------------
def test_png(coffee, tmp_path):
    out = render(chart(*coffee), tmp_path / "c.png")
    data = out.read_bytes()
    assert data.startswith(PNG) and len(data) > 20_000


def test_svg_has_the_labels(coffee, tmp_path):
    text = render(chart(*coffee, title="coffee"), tmp_path / "c.svg").read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text
    for label in ("hasCoffee(sue)", "going(cm, office(joe))", "wantsCoffee(sue, 140, 160)", "giveCoffee(sue)", "office(bill)"):
        assert label in text, label


def test_matplotlib_is_imported_only_to_draw():
    code = "import sys, tgolc.runtime.gantt, tgolc.runtime.monitor, tgolc.runtime.slack, tgolc.compiler.cli; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_tgolc_plot(coffee, tmp_path):
    _, schedule = coffee
    sched = tmp_path / "s.json"
    sched.write_text(schedule.dumps())
    out = tmp_path / "c.svg"
    r = run_cli("plot", COFFEE, sched, "-o", out)
    assert r.status == 0, r.err
    assert "hasCoffee(joe)" in out.read_text()
    again = run_cli("plot", COFFEE, sched, "-o", out)
    assert again.status == 2 and "refusing to overwrite" in again.err
    assert run_cli("plot", COFFEE, sched, "-o", out, "--force").status == 0


def test_tgolc_plot_wants_an_image_name(coffee, tmp_path):
    sched = tmp_path / "s.json"
    sched.write_text(coffee[1].dumps())
    r = run_cli("plot", COFFEE, sched, "-o", tmp_path / "c.txt")
    assert r.status == 2 and "name the file .png, .svg or .pdf" in r.err


def test_tgolc_plot_warns_about_an_invalid_schedule(coffee, tmp_path):
    model, schedule = coffee
    bad = type(schedule)(schedule.actions[:5], "x")
    sched = tmp_path / "s.json"
    sched.write_text(bad.dumps())
    r = run_cli("plot", COFFEE, sched, "-o", tmp_path / "c.png")
    assert r.status == 1 and "warning: the schedule is not an execution" in r.err
    assert (tmp_path / "c.png").read_bytes().startswith(PNG)


def test_compile_gantt(tmp_path):
    out = tmp_path / "coffee.png"
    r = run_cli("compile", COFFEE, "--gantt", out)
    assert r.status == 0, r.err
    assert out.read_bytes().startswith(PNG)
    assert run_cli("compile", COFFEE, "--gantt", tmp_path / "x.jpeg").status == 2


def test_a_chart_is_written_atomically(coffee, tmp_path, monkeypatch):
    """A drawing that fails leaves the old chart whole and no temporary file (compiler/output.py)."""
    import tgolc.runtime.plot as plot

    sched = tmp_path / "s.json"
    sched.write_text(coffee[1].dumps())
    out = tmp_path / "c.png"
    assert run_cli("plot", COFFEE, sched, "-o", out).status == 0
    good = out.read_bytes()

    def torn(c, path):
        path.write_bytes(PNG[:3])
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(plot, "render", torn)
    r = run_cli("plot", COFFEE, sched, "-o", out, "--force")
    assert r.status == 1 and "No space left" in r.err and "internal error" not in r.err, r
    assert out.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png", "s.json"]


def test_a_chart_in_a_missing_directory_is_refused(coffee, tmp_path):
    sched = tmp_path / "s.json"
    sched.write_text(coffee[1].dumps())
    r = run_cli("plot", COFFEE, sched, "-o", tmp_path / "nowhere" / "c.png")
    assert r.status == 2 and "does not exist" in r.err, r
