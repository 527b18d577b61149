"""The execution monitor (runtime/monitor.py) and what it stands on: timelines with free times
(runtime/timeline.py), exact re-timing (runtime/timing.py), continuations (runtime/continuations.py).

The scenario of the README is pinned here: on examples/coffee.gol (the optimal schedule serves joe,
bill, mary, sue and ends at 155) the robot comes back from bill at 123 instead of 116 (re-timed,
mary then sue, ending at 158), picks up the next coffee at 128 (mary then sue no longer fits: it
re-plans to sue then mary, ending at 168), and arrives at sue's office at 150 (no continuation:
mary's window can no longer be met). Every new schedule is checked given the executed prefix.
"""
from __future__ import annotations

import io
import json
import sys
from fractions import Fraction

import pytest
from tgolc.compiler.api import continue_model, load_model, load_model_text
from tgolc.runtime.checker import check_schedule
from tgolc.runtime.continuations import NoContinuation, Replanned, Search, can_do, check_given_prefix, replan
from tgolc.runtime.interpreter import interpret
from tgolc.runtime.monitor import Monitor, MonitorError, parse_observation
from tgolc.runtime.timeline import build_timeline
from tgolc.runtime.timing import BranchTimes, Facts
from tgolc.runtime.trace import Schedule, TimedAction

from tests.support import ROOT, run_cli

COFFEE = ROOT / "examples" / "coffee.gol"
F = Fraction


@pytest.fixture(scope="module")
def model():
    return load_model(COFFEE)


@pytest.fixture(scope="module")
def plan(model) -> Schedule:
    """joe, bill, mary, sue, ending at 155: the compiler's optimum, with chooseTimes' times."""
    schedule = interpret(model, all=True).executions[1].schedule
    assert schedule.actions[-1] == TimedAction("giveCoffee", ("sue",), F(155))
    return schedule


def observe_plan(mon: Monitor, plan: Schedule, upto: int) -> None:
    for a in plan.actions[:upto]:
        assert mon.observe(a.name, a.args, a.time).status == "on-schedule"


def served(rest) -> list[str]:
    return [a.args[0] for a in rest if a.name == "giveCoffee"]


def given_prefix_ok(model, mon: Monitor) -> bool:
    return check_given_prefix(model, mon.executed, mon.rest).valid


# ---------------------------------------------------------------------------------------------
# the README scenario
def test_back_from_bill_a_little_late_is_retimed_mary_then_sue(model, plan):
    mon = Monitor(model, plan)
    observe_plan(mon, plan, 11)
    u = mon.observe("endGo", ("office(bill)", "cm"), F(123))
    assert u.status == "retimed"
    assert u.deviation is not None and (u.deviation.expected, u.deviation.observed) == (116, 123)
    assert served(u.rest) == ["mary", "sue"]
    assert [a.time for a in u.rest] == [123, 123, 133, 133, 133, 143, 143, 143, 158, 158]
    assert u.objective == ("makespan", 158)
    assert given_prefix_ok(model, mon)
    # the plain checker rejects it: travel took 15 instead of travelTime 8, which is what a deviation is
    assert not check_schedule(model, mon.schedule).valid


def test_later_replans_to_sue_then_mary(model, plan):
    mon = Monitor(model, plan)
    observe_plan(mon, plan, 11)
    mon.observe("endGo", ("office(bill)", "cm"), F(123))
    u = mon.observe("pickupCoffee", (), F(128))
    assert u.status == "replanned"
    assert "wantsCoffee(sue, 140, 160) can no longer be met" in u.message
    assert served(u.rest) == ["sue", "mary"]
    assert u.objective == ("makespan", 168)
    assert u.verdict is not None and u.verdict.valid
    assert given_prefix_ok(model, mon)


def test_later_still_fails_naming_the_window(model, plan):
    mon = Monitor(model, plan)
    observe_plan(mon, plan, 11)
    mon.observe("endGo", ("office(bill)", "cm"), F(123))
    mon.observe("pickupCoffee", (), F(128))
    assert mon.observe("startGo", ("cm", "office(sue)"), F(128)).status == "on-schedule"
    u = mon.observe("endGo", ("cm", "office(sue)"), F(150))
    assert u.status == "failed"
    assert mon.failed and mon.rest == []
    assert len(u.reasons) == 1 and u.reasons[0].startswith("wantsCoffee(mary, 130, 170) can no longer be met")
    assert "coffee_robot.gol:55:9" in u.reasons[0]


def test_much_later_from_bill_fails_on_sues_window_alone(model, plan):
    mon = Monitor(model, plan)
    observe_plan(mon, plan, 11)
    u = mon.observe("endGo", ("office(bill)", "cm"), F(150))
    assert u.status == "failed"
    assert [r.split(" can no")[0] for r in u.reasons] == ["wantsCoffee(sue, 140, 160)"]


# ---------------------------------------------------------------------------------------------
# re-timing and re-planning without deviations: the plain checker accepts the result
def test_a_late_pickup_within_the_slack_is_retimed_exactly(model, plan):
    mon = Monitor(model, plan)
    u = mon.observe("pickupCoffee", (), F(81))
    assert u.status == "retimed" and u.deviation is None
    assert [a.time for a in u.rest[:3]] == [81, 91, 91]
    assert u.objective == ("makespan", 155)
    assert check_schedule(model, mon.schedule).valid


def test_the_planned_time_is_on_schedule(model, plan):
    mon = Monitor(model, plan)
    observe_plan(mon, plan, 6)
    u = mon.observe("pickupCoffee", (), F(100))
    assert u.status == "on-schedule"


def test_too_late_a_pickup_for_bill_fails_on_bills_window(model, plan):
    mon = Monitor(model, plan)
    observe_plan(mon, plan, 6)
    u = mon.observe("pickupCoffee", (), F(105))
    assert u.status == "failed"
    assert any(r.startswith("wantsCoffee(bill, 100, 110)") for r in u.reasons)


def test_a_replan_without_deviation_passes_the_plain_checker(model, plan):
    mon = Monitor(model, plan)
    observe_plan(mon, plan, 12)
    assert mon.observe("pickupCoffee", (), F(125)).status == "retimed"  # mary at 135, sue at 160: fits
    mon2 = Monitor(model, plan)
    observe_plan(mon2, plan, 12)
    u = mon2.observe("pickupCoffee", (), F(126))
    assert u.status == "replanned" and u.deviation is None
    assert served(u.rest) == ["sue", "mary"]
    assert check_schedule(model, mon2.schedule).valid


def test_observations_on_schedule_keep_the_plan(model, plan):
    mon = Monitor(model, plan)
    for a in plan.actions:
        u = mon.observe(a.name, a.args, a.time)
        assert u.status == "on-schedule"
    assert u.message == "the schedule is complete" and mon.rest == []
    assert mon.schedule.actions == plan.actions


# ---------------------------------------------------------------------------------------------
# rejections change nothing
@pytest.mark.parametrize("obs, why", [
    (("fly", (), 80), "not an action of the program"),
    (("giveCoffee", (), 80), "takes 1 argument"),
    (("giveCoffee", ("bob",), 80), "not an object of sort Person"),
    (("giveCoffee", ("sue",), 85), "cannot perform giveCoffee(sue) here"),
    (("startGo", ("cm", "office(sue)"), 81), "cannot perform startGo(cm, office(sue)) here"),
    (("startGo", ("cm", "office(joe)"), 79), "time goes backwards"),
])
def test_observations_that_contradict_the_program_are_rejected(model, plan, obs, why):
    mon = Monitor(model, plan)
    mon.observe("pickupCoffee", (), F(80))
    before = (list(mon.executed), list(mon.rest), mon.failed)
    u = mon.observe(*obs)
    assert u.status == "rejected" and why in u.message
    assert (list(mon.executed), list(mon.rest), mon.failed) == before


def test_before_the_start_is_rejected(model, plan):
    u = Monitor(model, plan).observe("pickupCoffee", (), F(-1))
    assert u.status == "rejected" and "before the start" in u.message


def test_after_the_end_is_rejected(model, plan):
    mon = Monitor(model, plan)
    observe_plan(mon, plan, len(plan.actions))
    u = mon.observe("pickupCoffee", (), F(200))
    assert u.status == "rejected"


def test_an_invalid_schedule_cannot_be_monitored(model, plan):
    bad = Schedule(plan.actions[:3], "x")
    with pytest.raises(MonitorError, match="not an execution"):
        Monitor(model, bad)


# ---------------------------------------------------------------------------------------------
# observation lines
@pytest.mark.parametrize("line, expected", [
    ("pickupCoffee 83", ("pickupCoffee", (), F(83))),
    ("startGo(cm, office(joe)) 84", ("startGo", ("cm", "office(joe)"), F(84))),
    ("startGo( cm ,office(joe) ) at 161/2", ("startGo", ("cm", "office(joe)"), F(161, 2))),
])
def test_observation_lines(line, expected):
    o = parse_observation(line)
    assert (o.name, o.args, o.time) == expected


@pytest.mark.parametrize("line, where", [("pickupCoffee", "<stdin>:3:1"), ("pickupCoffee 8x", "<stdin>:3:14"),
                                         ("giveCoffee(,) 3", "<stdin>:3:12")])
def test_unreadable_observation_lines_name_their_place(line, where):
    with pytest.raises(MonitorError) as e:
        parse_observation(line, 3)
    assert e.value.render().startswith(where)


def test_an_unreadable_line_is_rejected_by_the_monitor(model, plan):
    u = Monitor(model, plan).observe_text("pickupCoffee soon", 7)
    assert u.status == "rejected" and "<stdin>:7:" in u.message


# ---------------------------------------------------------------------------------------------
# the layers below
@pytest.fixture(scope="module")
def branch(model, plan) -> BranchTimes:
    timeline = build_timeline(model, [(a.name, a.args) for a in plan.actions])
    assert len(timeline.branches) == 1
    return BranchTimes(timeline.branches[0], "min")


def prefix_facts(plan, n) -> Facts:
    facts = Facts()
    for k, a in enumerate(plan.actions[:n]):
        facts = facts.add(k, a.time, None)
    return facts


def test_a_duration_is_a_deviation_a_choice_is_not(branch, plan):
    facts = prefix_facts(plan, 11)
    d = branch.deviation(facts, 11, F(123))  # endGo(office(bill), cm): t + delta
    assert d is not None and d.expected == 116
    assert branch.deviation(prefix_facts(plan, 12), 12, F(125)) is None  # pickupCoffee(t + wait)
    assert branch.deviation(facts, 11, F(116)) is None


@pytest.mark.parametrize("n, late", [(0, 1), (6, 2), (11, 7), (12, 3), (12, 5)])
@pytest.mark.parametrize("policy", ["earliest", "latest"])
def test_the_fast_proved_times_are_the_exact_method(branch, plan, n, late, policy):
    facts = prefix_facts(plan, n)
    t = plan.actions[n].time + late
    facts = facts.add(n, t, branch.deviation(facts, n, t))
    fast = branch.choose(facts, policy)
    rest = [k for k in range(branch.n) if k not in facts.times]
    exact = branch.choose_exact(facts, rest, policy)
    assert fast is not None and fast.method == "lp+proof"
    assert (fast.times, fast.objective) == (exact.times, exact.objective)


def test_the_timeline_gives_chooseTimes(branch, plan):
    chosen = branch.choose(Facts())
    assert [chosen.times[k] for k in range(branch.n)] == [a.time for a in plan.actions]


def test_can_do_uses_the_observed_times(model, plan):
    steps = [(a.name, a.args) for a in plan.actions]
    assert can_do(model, [], steps[0]) is None
    picked = [TimedAction("pickupCoffee", (), F(80))]
    assert can_do(model, picked, ("startGo", ("cm", "office(joe)"))) is None
    # a pickup at 80 can only be joe's: with the time free, sue's would be fine
    assert can_do(model, picked, ("startGo", ("cm", "office(sue)"))) is not None
    assert can_do(model, [TimedAction("pickupCoffee", (), F(125))], ("startGo", ("cm", "office(sue)"))) is None


def test_replan_finds_the_best_continuation(model, plan):
    executed = list(plan.actions[:11]) + [TimedAction("endGo", ("office(bill)", "cm"), F(128))]
    found = replan(model, executed, ("makespan", None))
    assert isinstance(found, Replanned) and found.proven
    assert found.objective == 168 and found.steps[:12] == [(a.name, a.args) for a in executed]
    assert set(found.deviations) == {11}


def test_no_continuation_is_explained(model, plan):
    executed = list(plan.actions[:11]) + [TimedAction("endGo", ("office(bill)", "cm"), F(140))]
    found = replan(model, executed, ("makespan", None))
    assert isinstance(found, NoContinuation) and found.complete
    whats = sorted(r.label.what for r in found.reasons)
    assert whats == ["wantsCoffee(mary, 130, 170)", "wantsCoffee(sue, 140, 160)"]


# ---------------------------------------------------------------------------------------------
# re-planning with the MILP of every continuation (compiler.api.continue_model)
def test_the_milp_with_the_prefix_fixed_replans_to_sue_then_mary(model, plan):
    executed = list(plan.actions[:11]) + [TimedAction("endGo", ("office(bill)", "cm"), F(123)),
                                          TimedAction("pickupCoffee", (), F(128))]
    found = continue_model(model, executed, ("makespan", None))
    assert found.status == "optimal" and found.provably_bounded
    assert found.steps[:13] == [(a.name, a.args) for a in executed]
    assert [args[0] for name, args in found.steps[13:] if name == "giveCoffee"] == ["sue", "mary"]


def test_the_milp_finds_no_continuation_where_there_is_none(model, plan):
    executed = list(plan.actions[:11]) + [TimedAction("endGo", ("office(bill)", "cm"), F(140))]
    found = continue_model(model, executed, ("makespan", None))
    assert found.status == "infeasible" and found.steps is None and found.provably_bounded


def test_a_prefix_the_program_cannot_perform_has_no_continuation(model, plan):
    found = continue_model(model, [TimedAction("giveCoffee", ("sue",), F(1))], ("makespan", None))
    assert found.status == "infeasible" and found.steps is None


@pytest.mark.parametrize("upto, late", [(1, 0), (1, 3), (4, 2), (6, 5), (11, 0), (12, 7), (12, 12), (13, 4), (16, 1)])
def test_milp_and_interpreter_replan_to_the_same_makespan(model, plan, upto, late):
    """Differential: the best continuation of a prefix whose last action came `late`, by the MILP and
    by the interpreter's complete branch and bound, timed and checked by the monitor the same way."""
    executed = list(plan.actions[:upto - 1]) + [TimedAction(plan.actions[upto - 1].name, plan.actions[upto - 1].args,
                                                            plan.actions[upto - 1].time + late)]
    by_milp = continue_model(model, executed, ("makespan", None))
    by_search = replan(model, executed, ("makespan", None), Search(time_limit=60))
    if isinstance(by_search, NoContinuation):
        assert by_search.complete and by_milp.status == "infeasible"
        return
    assert by_search.proven and by_milp.status == "optimal"
    ends = []
    for steps in (by_milp.steps, by_search.steps):
        times = BranchTimes(build_timeline(model, steps, ("makespan", None)).branches[0], "min")
        facts = Facts()
        for k, a in enumerate(executed):
            facts = facts.add(k, a.time, times.deviation(facts, k, a.time))
        ends.append(times.choose(facts, "earliest").objective)
    assert ends[0] == ends[1] == by_search.objective


def test_the_monitor_replans_with_the_milp_and_falls_back_to_the_search(model, plan):
    for milp in (True, False):
        mon = Monitor(model, plan, search=Search(planner=continue_model if milp else None))
        observe_plan(mon, plan, 11)
        assert mon.observe("endGo", ("office(bill)", "cm"), F(123)).status == "retimed"
        u = mon.observe("pickupCoffee", (), F(128))
        assert u.status == "replanned" and served(u.rest) == ["sue", "mary"] and u.objective == ("makespan", 168)
        assert given_prefix_ok(model, mon)


def test_robust_monitoring_keeps_every_schedule_valid(model, plan):
    mon = Monitor(model, plan, times="robust")
    u = mon.observe("pickupCoffee", (), F(81))
    assert u.status == "retimed" and check_schedule(model, mon.schedule).valid
    observe_plan_rest = [(a.name, a.args, a.time) for a in mon.rest[:4]]
    for name, args, t in observe_plan_rest:
        assert mon.observe(name, args, t).status == "on-schedule"
    assert check_schedule(model, mon.schedule).valid


# ---------------------------------------------------------------------------------------------
# the command line
SESSION = [f"{a.name}{'(' + ', '.join(a.args) + ')' if a.args else ''} {a.time}" for a in
           interpret(load_model(COFFEE), all=True).executions[1].schedule.actions[:11]]
SESSION += ["endGo(office(bill), cm) 123  # a little late", "pickupCoffee 128", "startGo(cm, office(sue)) 128",
            "endGo(cm, office(sue)) 150"]


@pytest.fixture()
def schedule_file(tmp_path, plan):
    path = tmp_path / "coffee.json"
    path.write_text(plan.dumps())
    return path


def monitor_cli(monkeypatch, *argv, lines):
    monkeypatch.setattr(sys, "stdin", io.StringIO("\n".join(lines) + "\n"))
    return run_cli("monitor", *argv)


def test_the_monitor_session(monkeypatch, schedule_file):
    r = monitor_cli(monkeypatch, COFFEE, schedule_file, lines=SESSION)
    assert r.status == 1, r.err  # it ends failed
    assert "endGo(office(bill), cm) at 123: re-timed" in r.out
    assert "pickupCoffee at 128: re-planned" in r.out
    assert "endGo(cm, office(sue)) at 150: failed" in r.out
    assert "wantsCoffee(mary, 130, 170) can no longer be met" in r.out
    assert "Traceback" not in r.out + r.err


def test_the_monitor_session_as_json(monkeypatch, schedule_file):
    r = monitor_cli(monkeypatch, COFFEE, schedule_file, "--json", lines=SESSION + ["fly 1"])
    docs = [json.loads(line) for line in r.out.splitlines()]
    assert [d["status"] for d in docs[11:]] == ["retimed", "replanned", "on-schedule", "failed", "rejected"]
    assert docs[11]["deviation"] == {"expected": "116", "observed": "123"}
    assert docs[12]["checked"] is True and docs[12]["objective"] == {"name": "makespan", "value": "168"}


def test_a_rejected_line_gives_exit_status_2(monkeypatch, schedule_file):
    r = monitor_cli(monkeypatch, COFFEE, schedule_file, lines=["pickupCoffee 80", "pickupCoffee soon"])
    assert r.status == 2
    assert "<stdin>:2:14" in r.out


def test_a_bad_schedule_file_is_a_usage_error(monkeypatch, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    r = monitor_cli(monkeypatch, COFFEE, bad, lines=[])
    assert r.status == 2 and "schedule error" in r.err


# ---------------------------------------------------------------------------------------------
# issue 10, item 11: a truncated last line is never acted upon; --max-extra reaches the MILP; a completed
# schedule names no `None` time
def test_a_last_line_without_its_newline_is_refused_as_truncated(monkeypatch, schedule_file):
    monkeypatch.setattr(sys, "stdin", io.StringIO("pickupCoffee 80\nstartGo(cm, office(joe)) 8"))
    r = run_cli("monitor", COFFEE, schedule_file)
    assert r.status == 2, r
    assert "pickupCoffee at 80: on schedule" in r.out
    assert "cut short" in r.out and "not acted upon" in r.out
    assert "at 8:" not in r.out and "re-planned" not in r.out and "re-timed" not in r.out


def test_a_truncated_line_leaves_the_monitor_as_it_was(model, plan):
    mon = Monitor(model, plan)
    assert mon.observe_line("pickupCoffee 80\n", 1).status == "on-schedule"
    rest = list(mon.rest)
    u = mon.observe_line("startGo(cm, office(joe)) 8", 2)
    assert u.status == "rejected" and u.observation is None and mon.rest == rest and len(mon.executed) == 1
    assert mon.observe_line("   # a comment, no newline", 3) is None


def test_max_extra_is_the_milps_limit_when_it_replans(monkeypatch, model, plan):
    import tgolc.compiler.api as api
    from tgolc.runtime.continuations import best_continuation

    asked = {}
    real = api.continue_model

    def spy(*args, **kwargs):
        asked.update(kwargs)
        return real(*args, **kwargs)
    monkeypatch.setattr(api, "continue_model", spy)
    executed = list(plan.actions[:1])
    best_continuation(model, executed, ("makespan", None), Search(max_extra=7, planner=api.continue_model))
    assert asked["max_actions"] == 7


def test_a_continuation_longer_than_max_actions_is_not_found_by_the_milp(model, plan):
    executed = list(plan.actions[:1])
    short = continue_model(model, executed, max_actions=3)  # the rest needs 21 more actions
    assert short.steps is None and short.status == "infeasible" and not short.provably_bounded
    enough = continue_model(model, executed, max_actions=200)  # every continuation fits: the proven bound
    assert enough.status == "optimal" and enough.provably_bounded and len(enough.steps) == 22


def test_an_action_after_the_schedule_is_complete_names_no_none(model, plan):
    mon = Monitor(model, plan)
    observe_plan(mon, plan, len(plan.actions))
    u = mon.observe("pickupCoffee", (), F(160))
    assert u.status == "rejected" and "None" not in u.message, u.message
    assert u.message == "the program has finished, but the schedule goes on with pickupCoffee"


# ---------------------------------------------------------------------------------------------
# exogenous actions (issue 14): an observed action of the world is no rejection; its effects apply and the
# program goes on from the situation it leaves
ALARM = ROOT / "tests" / "cases" / "programs" / "exogenous_alarm.gol"


@pytest.fixture(scope="module")
def alarm_model():
    return load_model(ALARM)


def _alarm_monitor(alarm_model) -> Monitor:
    plan = interpret(alarm_model).executions[0].schedule
    assert [(a.name, a.time) for a in plan.actions] == [("work", 2), ("work", 5)]
    return Monitor(alarm_model, plan, search=Search(planner=continue_model))


def test_an_observed_exogenous_action_replans_the_reaction(alarm_model):
    mon = _alarm_monitor(alarm_model)
    assert mon.observe("work", (), F(2)).status == "on-schedule"
    update = mon.observe("alarm", (), F(3))
    assert update.status == "replanned", update.message
    assert "the world performed alarm, an exogenous action" in update.message
    assert update.rest == [TimedAction("evacuate", (), F(4))]
    assert update.verdict is not None and update.verdict.valid
    assert mon.observe("evacuate", (), F(4)).status == "on-schedule"
    assert check_schedule(alarm_model, mon.schedule).valid


def test_an_exogenous_action_that_leaves_no_continuation_fails(alarm_model):
    mon = _alarm_monitor(alarm_model)
    update = mon.observe("alarm", (), F(1))
    assert update.status == "failed"
    assert any("the precondition of work" in r for r in update.reasons), update.reasons


def test_an_exogenous_action_going_back_in_time_is_rejected(alarm_model):
    mon = _alarm_monitor(alarm_model)
    mon.observe("work", (), F(2))
    update = mon.observe("alarm", (), F(1))
    assert update.status == "rejected" and "time goes backwards" in update.message
    assert mon.rest == [TimedAction("work", (), F(5))]


def test_the_milp_with_an_exogenous_action_in_the_prefix(alarm_model):
    """The prefix walk applies the world's action where it happened (its effects count as changes, so the
    program's test `alarmRaised` is not decided by the initial value): the MILP's continuation evacuates."""
    after_alarm = continue_model(alarm_model, [TimedAction("work", (), F(2)), TimedAction("alarm", (), F(3))])
    assert after_alarm.status == "optimal" and after_alarm.steps == [("work", ()), ("alarm", ()), ("evacuate", ())]
    too_early = continue_model(alarm_model, [TimedAction("alarm", (), F(1))])
    assert too_early.status == "infeasible" and too_early.provably_bounded
    at_the_end = continue_model(alarm_model, [TimedAction("work", (), F(2)), TimedAction("work", (), F(5)),
                                              TimedAction("alarm", (), F(6))])
    assert at_the_end.status == "optimal" and at_the_end.steps[-1] == ("alarm", ())


# an exogenous action whose effect reads an object-valued fluent that the program changed: the prefix walk
# evaluated it in the initial object state (pos + dist(a), not pos + dist(b)) and the MILP found no continuation
BUMP = """
sort Loc = {a, b};
function dist(Loc): number;
dist(a) = 1; dist(b) = 10;
fluent loc: Loc { initially a; = l after go(l, t); }
fluent pos: number { initially 0; = pos + dist(loc) after bump(t); }
action go(l: Loc, t);
exogenous action bump(t);
action done(t);
action wait(t);
main { go(b, 1); { ?(pos >= 10); done(now + 1) | ?(pos < 10); wait(now + 1) } }
"""


def test_an_exogenous_effect_reads_the_object_state_the_prefix_left():
    model = load_model_text(BUMP, "bump.gol")
    executed = [TimedAction("go", ("b",), F(1)), TimedAction("bump", (), F(2))]
    assert continue_model(model, executed).status != "infeasible"
    mon = Monitor(model, interpret(model).executions[0].schedule, search=Search(planner=continue_model))
    assert mon.observe("go", ("b",), F(1)).status == "on-schedule"
    update = mon.observe("bump", (), F(2))
    assert update.status == "replanned", update.message
    assert update.rest == [TimedAction("done", (), F(3))]


# numeric arguments are numbers: `5.0`, `10/2` and `5` are one argument (they were compared as text)
COMPUTED = ROOT / "tests" / "cases" / "programs" / "numeric_args_computed.gol"


@pytest.mark.parametrize("written", ["5", "5.0", "10/2", "50e-1"])
def test_an_observed_numeric_argument_is_compared_as_a_number(monkeypatch, tmp_path, written):
    plan = interpret(load_model(COMPUTED)).executions[0].schedule
    assert [(a.name, a.args, a.time) for a in plan.actions] == [("drive", ("mine", "5"), F(5))]
    path = tmp_path / "plan.json"
    path.write_text(plan.dumps())
    r = monitor_cli(monkeypatch, COMPUTED, path, "--json", lines=[f"drive(mine, {written}) 5", f"drive(mine, {written}) 6"])
    docs = [json.loads(line) for line in r.out.splitlines()]
    assert docs[0]["status"] == "on-schedule", docs[0]
    assert r.status == 2 and docs[1]["status"] == "rejected"  # the schedule is complete: nothing more to do


# the MILP continuation does not model numeric arguments over unknowns (continue_model: unsupported): the
# monitor re-plans with the interpreter's search, says so, and the search's continuation has numbers for
# its arguments (they were the store's unknowns printed as text, `1*0`, and no timeline fitted: "failed")
PROGRAMS = ROOT / "tests" / "cases" / "programs"


def _compiled_plan(tmp_path, program):
    path = tmp_path / "plan.json"
    r = run_cli("compile", program, "-o", path)
    assert r.status == 0, r.err
    return path


def test_an_unsupported_milp_continuation_is_replanned_by_the_search(monkeypatch, tmp_path):
    program = PROGRAMS / "numeric_args.gol"
    r = monitor_cli(monkeypatch, program, _compiled_plan(tmp_path, program), "--json",
                    lines=["drive(mine, 4) 1", "refuel(5) 6"])
    assert r.status == 0, r.out + r.err
    docs = [json.loads(line) for line in r.out.splitlines()]
    assert docs[1]["status"] == "replanned" and docs[1]["planner"] == "search", docs[1]
    assert "by the interpreter's search" in docs[1]["message"] and docs[1]["checked"] is True
    assert docs[1]["rest"] == [{"name": "drive", "args": ["depot", "4"], "time": "7"}]


def test_a_searched_continuation_gets_numbers_for_its_numeric_arguments(monkeypatch, tmp_path):
    program = PROGRAMS / "numargs_window.gol"
    plan = interpret(load_model(program)).executions[0].schedule  # one load of 6 at 3 (the corpus's first answer)
    assert [(a.name, a.args) for a in plan.actions] == [("arrive", ()), ("load", ("6",))]
    path = tmp_path / "plan.json"
    path.write_text(plan.dumps())
    r = monitor_cli(monkeypatch, program, path, lines=["arrive 1", "load(3) 2"])
    assert r.status == 0, r.out + r.err
    assert "load(3) at 2: re-planned" in r.out and "by the interpreter's search" in r.out, r.out
    assert "load(3)" in r.out.split("re-planned", 1)[1] and "checked: valid" in r.out, r.out  # a second load of 3 at 3
    assert "makespan = 3" in r.out.split("re-planned", 1)[1], r.out
