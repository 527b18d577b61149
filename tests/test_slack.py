"""Slack and times to taste (runtime/slack.py, runtime/robust.py) and their compile flags.

Worked out by hand for coffee (joe, bill, mary, sue; makespan 155): joe's pickup can move in
[80, 82] (later, bill's window [100, 110] is missed), bill's with it, and with makespan <= 155
everything from mary's pickup at 120 on is fixed. Robust times centre the arrivals in their
windows as far as the others allow: joe at 91 and bill at 109 minimise (g_j - 95)^2 + (g_b - 105)^2
with g_b = g_j + 18.
"""
from __future__ import annotations

import json
from fractions import Fraction

import pytest
from tgolc.compiler.api import load_model, load_model_text
from tgolc.runtime import robust
from tgolc.runtime.checker import check_schedule
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.slack import TimesError, retimed, slack, slack_table
from tgolc.runtime.trace import Schedule, TimedAction, load_schedule

from tests.support import ROOT, run_cli

COFFEE = ROOT / "examples" / "coffee.gol"
MAKESPAN = ("makespan", None)


@pytest.fixture(scope="module")
def model():
    return load_model(COFFEE)


@pytest.fixture(scope="module")
def plan(model) -> Schedule:
    return interpret(model, all=True).executions[1].schedule


def test_coffee_slack(model, plan):
    ranges = slack(model, plan, MAKESPAN)
    assert [(r.earliest, r.latest) for r in ranges[:12]] == [(a.time, a.time + 2) for a in plan.actions[:12]]
    assert all(r.earliest == r.latest == a.time for r, a in zip(ranges[12:], plan.actions[12:]))
    assert not any(r.earliest_open or r.latest_open for r in ranges)


def test_without_an_objective_bound_the_slack_is_wider(model, plan):
    ranges = slack(model, plan, ("none", None))
    assert (ranges[-1].earliest, ranges[-1].latest) == (155, 160)  # sue's window


def test_slack_table(model, plan):
    text = slack_table(plan, slack(model, plan, MAKESPAN))
    assert text.splitlines()[0].split() == ["step", "time", "earliest", "latest", "slack", "action"]
    assert text.splitlines()[1].split() == ["1", "80", "80", "82", "2", "pickupCoffee"]


def program(text: str):
    return load_model_text(text, "<test>")


def one(model, steps):
    return Schedule([TimedAction(n, a, Fraction(t)) for n, a, t in steps], "<test>")


def test_an_unbounded_latest_time():
    m = program("action a(t); main { pi t [ ?(t >= 3); a(t) ] }")
    s = one(m, [("a", (), 3)])
    assert slack(m, s, ("none", None))[0].latest is None
    assert slack(m, s, MAKESPAN)[0].latest == 3
    with pytest.raises(TimesError, match="arbitrarily late"):
        retimed(m, s, ("none", None), "latest")


def test_a_strict_bound_is_open():
    m = load_model(ROOT / "tests" / "cases" / "programs" / "strict.gol")
    s = interpret(m).executions[0].schedule
    r = slack(m, s, MAKESPAN)[0]
    assert (r.earliest, r.latest, r.earliest_open, r.latest_open) == (2, 5, True, True)
    later, notes = retimed(m, s, MAKESPAN, "latest")
    assert check_schedule(m, later).valid and any("not attained" in n for n in notes)


def test_two_branches_slack_is_their_union_under_the_best_objective():
    m = program("action a(t); main { pi t [ ?(t >= 1 and t <= 2); a(t) ] | pi t [ ?(t >= 5 and t <= 6); a(t) ] }")
    s = one(m, [("a", (), 1)])
    assert (slack(m, s, MAKESPAN)[0].earliest, slack(m, s, MAKESPAN)[0].latest) == (1, 1)
    r = slack(m, s, ("none", None))[0]
    assert (r.earliest, r.latest) == (1, 6)


@pytest.mark.parametrize("policy, first, bill", [("earliest", 80, 108), ("latest", 82, 110), ("robust", 81, 109)])
def test_times_to_taste(model, plan, policy, first, bill):
    new, notes = retimed(model, plan, MAKESPAN, policy)
    assert [(a.name, a.args) for a in new.actions] == [(a.name, a.args) for a in plan.actions]
    assert new.actions[0].time == first
    assert next(a.time for a in new.actions if a.name == "giveCoffee" and a.args == ("bill",)) == bill
    assert new.objective == ("makespan", 155) and not notes
    assert check_schedule(model, new).valid


def test_robust_windows_are_the_tests_two_sided_bounds(model, plan):
    from tgolc.runtime.slack import branch_times
    ws = robust.windows(branch_times(model, plan, MAKESPAN)[0].branch)
    assert sorted(w.label.what for w in ws) == ["wantsCoffee(bill, 100, 110)", "wantsCoffee(joe, 90, 100)",
                                                "wantsCoffee(mary, 130, 170)", "wantsCoffee(sue, 140, 160)"]
    assert all(w.hi - w.lo in (10, 20, 40) for w in ws)


def test_robust_falls_back_to_the_exact_rule_and_says_so(model, plan, monkeypatch):
    def wrong(bt, facts, targets, value):  # a QP answer that violates the constraints
        return {k: Fraction(0) for k in range(len(bt.branch.store.vars))}
    monkeypatch.setattr(robust, "solve_qp", wrong)
    new, notes = retimed(model, plan, MAKESPAN, "robust")
    assert check_schedule(model, new).valid
    assert any("exact LP rule" in n for n in notes)


def test_robust_centres_a_window():
    m = program("action a(t); action b(t); main { pi t [ ?(t >= 2 and t <= 8); a(t) ]; b(10) }")
    s = one(m, [("a", (), 2), ("b", (), 10)])
    new, _ = retimed(m, s, MAKESPAN, "robust")
    assert [a.time for a in new.actions] == [5, 10]


def test_robust_without_windows_centres_each_slack_interval():
    m = program("action a(t); action b(t); main { pi t [ ?(t >= 2); a(t) ]; b(10) }")  # a in [2, 10]: order only
    s = one(m, [("a", (), 2), ("b", (), 10)])
    new, _ = retimed(m, s, MAKESPAN, "robust")
    assert [a.time for a in new.actions] == [6, 10]


# ---------------------------------------------------------------------------------------------
def test_compile_slack_json(tmp_path):
    out = tmp_path / "s.json"
    r = run_cli("compile", COFFEE, "--slack", "-o", out)
    assert r.status == 0, r.err
    assert "earliest" in r.out.splitlines()[0]
    doc = json.loads(out.read_text())
    assert doc["actions"][0] | {} == {"name": "pickupCoffee", "args": [], "time": "80", "earliest": "80", "latest": "82"}
    assert doc["times"] == "earliest"
    assert load_schedule(str(out)).actions[0].time == 80  # still a tgolc-schedule/1 file


def test_compile_unbounded_latest_is_null_and_inf(tmp_path):
    prog = tmp_path / "p.gol"
    prog.write_text("action a(t); main { pi t [ ?(t >= 3); a(t) ] }\n")
    r = run_cli("compile", prog, "--slack", "--objective", "none", "--json")
    doc = json.loads(r.out)
    assert doc["actions"][0]["latest"] is None
    r = run_cli("compile", prog, "--slack", "--objective", "none")
    assert r.out.splitlines()[1].split()[:4] == ["1", "3", "3", "inf"]


@pytest.mark.parametrize("policy", ["latest", "robust"])
def test_compile_times(policy):
    r = run_cli("compile", COFFEE, "--times", policy, "--json")
    assert r.status == 0, r.err
    doc = json.loads(r.out)
    assert doc["times"] == policy and doc["objective"]["value"] == "155"
    assert doc["actions"][0]["time"] == {"latest": "82", "robust": "81"}[policy]


def test_compile_latest_without_a_bound_is_an_error(tmp_path):
    prog = tmp_path / "p.gol"
    prog.write_text("action a(t); main { pi t [ ?(t >= 3); a(t) ] }\n")
    r = run_cli("compile", prog, "--times", "latest", "--objective", "none")
    assert r.status == 2 and "arbitrarily late" in r.err and "Traceback" not in r.err


# ---------------------------------------------------------------------------------------------
def test_snap_finds_the_simplest_rational_within_the_tolerance():
    from tgolc.runtime.lp import simplest_between, snap
    assert snap(106.9999999, 1e-6) == 107 and snap(91.33333333, 1e-6) == Fraction(274, 3)
    assert snap(80.5) == Fraction(161, 2) and snap(-2.5) == Fraction(-5, 2) and snap(1e-12) == 0
    assert simplest_between(Fraction(1, 3), Fraction(1, 2)) == Fraction(1, 2)
    assert simplest_between(Fraction(31, 100), Fraction(32, 100)) == Fraction(5, 16)


def test_exact_completion_keeps_equalities_exact():
    from tgolc.compiler.semantics.linear import Lin
    from tgolc.runtime.lp import exact_completion
    # T1 = 120 + w, T2 = T1 + 10, with a float answer whose w is not a simple rational
    eqs = [Lin({1: 1, 0: -1}, -120), Lin({2: 1, 1: -1}, -10)]
    approx = {0: 0.0016694490818, 1: 120.0016694490818, 2: 130.0016694490818}
    v = exact_completion(eqs, approx, 1e-9)
    assert v[1] == 120 + v[0] and v[2] == v[1] + 10


def test_robust_times_on_a_generated_instance_are_exact():
    from tgolc.benchmarks.generators.coffee import generate
    from tgolc.benchmarks.monitor_retime import initial_schedule
    m = load_model_text(generate(6, 2), "coffee_n6.gol")
    s, _ = initial_schedule(m, 6, 2, False, 0)
    new, notes = retimed(m, s, MAKESPAN, "robust")
    assert not notes and check_schedule(m, new).valid
    assert new.objective == s.objective
