"""Schedules and compile results in notebooks: `_repr_html_` is a table of the actions, `_repr_svg_`
the Gantt chart, both well-formed markup naming every action."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from fractions import Fraction
from pathlib import Path

import pytest
from tgolc.compiler.api import compile_file, load_model
from tgolc.runtime.gantt import chart
from tgolc.runtime.trace import Schedule, TimedAction

COFFEE = Path(__file__).resolve().parent.parent / "examples" / "coffee.gol"
SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def result():
    return compile_file(COFFEE)


def _shown(a: TimedAction) -> str:
    return f"{a.name}({', '.join(a.args)})" if a.args else a.name


def test_compile_result_html_has_the_status_model_and_every_action(result):
    html = result._repr_html_()
    root = ET.fromstring(html)  # well-formed (XHTML-compatible) markup
    assert root.tag == "div" and "optimal" in html and "makespan = 155" in html and "checked: valid" in html
    cells = [[td.text for td in tr.findall("td")] for tr in root.iter("tr") if tr.findall("td")]
    assert cells == [[str(i), str(a.time), _shown(a)] for i, a in enumerate(result.schedule.actions, 1)]
    (svg,) = root.iter(f"{SVG}svg")  # the Gantt chart inline, below the table (front ends show the HTML only)
    assert "giveCoffee(sue)" in " ".join("".join(t.itertext()) for t in svg.iter(f"{SVG}text"))


def test_schedule_html_escapes_its_text():
    s = Schedule([TimedAction("go", ("a<b", "c&d"), Fraction(7, 2))], "<string>", objective=("makespan", Fraction(7, 2)))
    root = ET.fromstring(s._repr_html_())
    assert root.tag == "table"  # no chart: there is no program file to replay it with
    assert [td.text for td in root.iter("td")] == ["1", "7/2", "go(a<b, c&d)"]
    assert root.find("caption").text == "<string>, execution, makespan = 7/2"


def test_compile_result_svg_is_the_gantt_chart_with_every_action(result):
    svg = result._repr_svg_()
    root = ET.fromstring(svg)
    assert root.tag == f"{SVG}svg"
    text = " ".join("".join(t.itertext()) for t in root.iter(f"{SVG}text"))
    for a in result.schedule.actions:
        assert _shown(a) in text, a
    assert "hasCoffee(sue)" in text and "wantsCoffee(sue, 140, 160)" in text  # a fluent row and its window


def test_schedule_and_chart_svg_agree(result):
    model = load_model(COFFEE)
    by_schedule = result.schedule._repr_svg_()
    by_chart = chart(model, result.schedule, "t")._repr_svg_()
    count = lambda svg: sum(1 for _ in ET.fromstring(svg).iter(f"{SVG}text"))
    assert count(by_schedule) == count(by_chart)


def test_schedule_without_a_program_file_has_no_svg():
    s = Schedule([TimedAction("go", (), Fraction(1))], "<string>")
    assert s._repr_svg_() is None


def test_infeasible_result_shows_its_status_and_no_chart(tmp_path):
    prog = tmp_path / "never.gol"
    prog.write_text("action a(t) poss now >= 1 and now <= 0;\nmain { a(now) }\n")
    r = compile_file(prog)
    assert r.schedule is None and r._repr_svg_() is None
    html = r._repr_html_()
    ET.fromstring(html)
    assert r.status in html and "<table" not in html
