"""The shared corpus of temporal GOLOG cases that every layer's tests iterate over.

Each `Case` names a .gol program (in tests/cases/programs/ or examples/) and what is known about it,
worked out by hand from the program text (and, for coffee, from Section 6.1 of Reiter's KR'98 paper):

* `horizon`: the most actions an execution may have. Every execution of the program within the
  horizon is counted; the programs are written so that their interesting executions fit in it.
* `status`: "execution" or "no-execution" (within the horizon).
* `best_makespan`: the least time of the last action over all executions *and all time
  assignments* that satisfy the program's constraints (None when there is no execution). This is
  what a makespan-minimising compiler must find; it is attained by one of `valid`.
* `executions`: how many answers the paper's depth-first search gives within the horizon (one per
  derivation; None when unknown).
* `answers`: those answers, in search order, each with its times fixed by the paper's
  `chooseTimes` (earliest first action, then the next, ...). `makespans` are their last times.
  chooseTimes is lexicographic, so min(makespans) may exceed best_makespan (see lex_vs_makespan).
* `attained`: False when best_makespan is an infimum that no execution reaches (a strict inequality
  leaves it open): every execution's makespan is then above it, and none is optimal.
* `features`: what the program exercises. "rigid": every action time is determined by the actions
  before it, so the executions within the horizon are exactly `answers`.
* `valid`: executions that the trace checker must accept (not necessarily chooseTimes answers).
* `invalid`: schedules that the checker must reject, with the reason, the checker's `kind`
  ("time", "precondition", "constraint", "finished-early", "unfinished", "mismatch", "test") and
  the 1-based index of the first action no branch of the program can match (None: the end).

A schedule is a list of steps (name, args, time): args is a tuple of ground terms in .gol syntax
(without the time), time a string such as "80" or "7/3".
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from functools import cache
from pathlib import Path

from tgolc.runtime.trace import Schedule, TimedAction

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = Path(__file__).resolve().parent / "programs"
EXAMPLES = ROOT / "examples"

Step = tuple[str, tuple[str, ...], str]

KINDS = ("time", "precondition", "constraint", "finished-early", "unfinished", "mismatch", "test")


@dataclass(frozen=True)
class Invalid:
    schedule: list[Step]
    kind: str
    index: int | None
    why: str

    def __post_init__(self) -> None:
        assert self.kind in KINDS, self.kind
        assert self.index is None or 1 <= self.index <= len(self.schedule) or self.kind == "finished-early"


@dataclass(frozen=True)
class Case:
    id: str
    program: Path
    horizon: int
    status: str
    best_makespan: Fraction | None
    executions: int | None
    answers: list[list[Step]] | None = None
    valid: list[list[Step]] = field(default_factory=list)
    invalid: list[Invalid] = field(default_factory=list)
    features: tuple[str, ...] = ()
    attained: bool = True

    def __post_init__(self) -> None:
        assert self.status in ("execution", "no-execution")
        assert (self.status == "no-execution") == (self.best_makespan is None)
        if self.answers is not None and self.executions is not None:
            assert len(self.answers) == self.executions

    @property
    def makespans(self) -> list[Fraction] | None:
        if self.answers is None:
            return None
        return [makespan(a) for a in self.answers]

    def __str__(self) -> str:
        return self.id


def makespan(steps: list[Step], start: Fraction = Fraction(0)) -> Fraction:
    return Fraction(steps[-1][2]) if steps else start


def to_schedule(steps: list[Step], program: str = "") -> Schedule:
    """A corpus schedule as a runtime.trace.Schedule."""
    return Schedule([TimedAction(name, tuple(args), Fraction(time)) for name, args, time in steps], program)


def from_schedule(schedule: Schedule) -> list[Step]:
    """The inverse of to_schedule, with times written the way fmt_time writes them."""
    from tgolc.runtime.trace import fmt_time

    return [(a.name, tuple(a.args), fmt_time(a.time)) for a in schedule.actions]


@cache
def load(path: Path):
    """The resolved model of a program (cached: models are not modified by the runtime)."""
    from tgolc.compiler.api import load_model

    return load_model(path)


def replace(steps: list[Step], index: int, step: Step) -> list[Step]:
    """A copy with the 1-based `index`-th step replaced."""
    out = list(steps)
    out[index - 1] = step
    return out


def retime(steps: list[Step], index: int, time: str) -> list[Step]:
    name, args, _ = steps[index - 1]
    return replace(steps, index, (name, args, time))


def swap(steps: list[Step], i: int, j: int) -> list[Step]:
    out = list(steps)
    out[i - 1], out[j - 1] = out[j - 1], out[i - 1]
    return out


def drop(steps: list[Step], index: int) -> list[Step]:
    return steps[: index - 1] + steps[index:]


def duplicate(steps: list[Step], index: int) -> list[Step]:
    return steps[:index] + [steps[index - 1]] + steps[index:]


# ---------------------------------------------------------------------------------------------
# The coffee robot (Reiter, KR'98, Section 6.1). The first answer is the paper's printed schedule;
# the second serves joe, bill, mary, sue.
def _trip(a: str, b: str, t0, t1) -> list[Step]:
    return [("startGo", (a, b), str(t0)), ("endGo", (a, b), str(t1))]


def _delivery(person: str, pickup, travel, back=True) -> list[Step]:
    office = f"office({person})"
    arrive = pickup + travel
    steps = [("pickupCoffee", (), str(pickup)), *_trip("cm", office, pickup, arrive), ("giveCoffee", (person,), str(arrive))]
    if back:
        steps += _trip(office, "cm", arrive, arrive + travel)
    return steps


TRAVEL = {"sue": 15, "mary": 10, "bill": 8, "joe": 10}

COFFEE_PAPER: list[Step] = [
    ("pickupCoffee", (), "80"),
    ("startGo", ("cm", "office(joe)"), "80"),
    ("endGo", ("cm", "office(joe)"), "90"),
    ("giveCoffee", ("joe",), "90"),
    ("startGo", ("office(joe)", "cm"), "90"),
    ("endGo", ("office(joe)", "cm"), "100"),
    ("pickupCoffee", (), "100"),
    ("startGo", ("cm", "office(bill)"), "100"),
    ("endGo", ("cm", "office(bill)"), "108"),
    ("giveCoffee", ("bill",), "108"),
    ("startGo", ("office(bill)", "cm"), "108"),
    ("endGo", ("office(bill)", "cm"), "116"),
    ("pickupCoffee", (), "125"),
    ("startGo", ("cm", "office(sue)"), "125"),
    ("endGo", ("cm", "office(sue)"), "140"),
    ("giveCoffee", ("sue",), "140"),
    ("startGo", ("office(sue)", "cm"), "140"),
    ("endGo", ("office(sue)", "cm"), "155"),
    ("pickupCoffee", (), "155"),
    ("startGo", ("cm", "office(mary)"), "155"),
    ("endGo", ("cm", "office(mary)"), "165"),
    ("giveCoffee", ("mary",), "165"),
]

COFFEE_SECOND: list[Step] = (
    _delivery("joe", 80, 10) + _delivery("bill", 100, 8) + _delivery("mary", 120, 10) + _delivery("sue", 140, 15, back=False)
)

# other executions: bill's pickup 2 later (his window allows it), mary's pickup as late as her window allows
COFFEE_LATE: list[Step] = (
    _delivery("joe", 80, 10) + _delivery("bill", 102, 8) + _delivery("sue", 125, 15) + _delivery("mary", 160, 10, back=False)
)
COFFEE_SECOND_LATE: list[Step] = (
    _delivery("joe", 82, 10) + _delivery("bill", 102, 8) + _delivery("mary", 125, 10) + _delivery("sue", 145, 15, back=False)
)


def sing(steps: list[Step]) -> list[Step]:
    """The singing waiter's version of a coffee schedule (Section 6.2): every trip is
    startGo(t); startSing(t); endSing(t + d); endGo(t + d)."""
    out: list[Step] = []
    for i, step in enumerate(steps):
        out.append(step)
        if step[0] == "startGo":
            end = steps[i + 1]
            assert end[0] == "endGo"
            out += [("startSing", (), step[2]), ("endSing", (), end[2])]
    return out


COFFEE = Case(
    "coffee", EXAMPLES / "coffee.gol", horizon=22, status="execution", best_makespan=Fraction(155), executions=2,
    answers=[COFFEE_PAPER, COFFEE_SECOND],
    valid=[COFFEE_PAPER, COFFEE_SECOND, COFFEE_LATE, COFFEE_SECOND_LATE],
    invalid=[
        Invalid(retime(COFFEE_PAPER, 3, "91"), "constraint", 3,
                "time shifted: the trip to joe's office takes exactly travelTime = 10, so endGo is at 90"),
        Invalid(retime(COFFEE_PAPER, 1, "79"), "constraint", 1,
                "time shifted: picked up at 79, joe would get his coffee at 89, before his window [90, 100]"),
        Invalid(swap(COFFEE_PAPER, 2, 3), "mismatch", 2, "two actions swapped: endGo before its startGo"),
        Invalid(drop(COFFEE_PAPER, 4), "mismatch", 4, "giveCoffee(joe) dropped: the robot leaves with the cup"),
        Invalid(duplicate(COFFEE_PAPER, 4), "mismatch", 5, "giveCoffee(joe) twice: the program goes back to cm"),
        Invalid(replace(COFFEE_PAPER, 4, ("giveCoffee", ("sue",), "90")), "mismatch", 4,
                "wrong argument: the robot is in joe's office"),
        Invalid(COFFEE_PAPER + [("pickupCoffee", (), "170")], "finished-early", 23,
                "an action appended after everyone has coffee: the program has finished"),
        Invalid(retime(COFFEE_PAPER, 7, "95"), "constraint", 7,
                "time going backwards (95 after 100); the program's own constraint wait >= 0 already excludes it"),
        Invalid(COFFEE_PAPER[:-1], "unfinished", None, "too short: mary never gets her coffee"),
        Invalid([], "unfinished", None, "empty: nobody gets coffee"),
        Invalid(replace(COFFEE_PAPER, 6, ("fly", (), "100")), "mismatch", 6, "fly is not an action"),
        Invalid(replace(COFFEE_PAPER, 6, ("endGo", ("office(joe)",), "100")), "mismatch", 6,
                "endGo given one argument besides the time instead of two"),
        Invalid(replace(COFFEE_PAPER, 6, ("endGo", ("office(joe)", "moon"), "100")), "mismatch", 6,
                "moon is not a Location"),
        Invalid(COFFEE_PAPER[:18] + _delivery("mary", 161, 10, back=False), "constraint", 19,
                "mary's coffee would arrive at 171, after her window [130, 170]"),
        Invalid(COFFEE_SECOND[:12] + _delivery("sue", 120, 15) + _delivery("mary", 150, 10, back=False), "mismatch", 14,
                "a pickup at 120 only fits mary (sue would get it at 135, before her window [140, 160]), "
                "so the robot cannot then head for sue's office"),
    ],
    features=("paper", "pi-relation", "real-pi", "if-else", "recursion", "now", "functional-fluent", "universal"),
)

SINGING = Case(
    "singing", EXAMPLES / "singing.gol", horizon=36, status="execution", best_makespan=Fraction(155), executions=2,
    answers=[sing(COFFEE_PAPER), sing(COFFEE_SECOND)],
    valid=[sing(COFFEE_PAPER), sing(COFFEE_SECOND), sing(COFFEE_LATE)],
    invalid=[
        Invalid(drop(sing(COFFEE_PAPER), 3), "mismatch", 3, "the robot does not sing on its first trip"),
        Invalid(retime(sing(COFFEE_PAPER), 4, "89"), "constraint", 4, "the song must last the whole trip (10)"),
        Invalid(COFFEE_PAPER, "mismatch", 3, "the plain robot's schedule: the singing waiter sings after startGo"),
        Invalid(swap(sing(COFFEE_PAPER), 4, 5), "mismatch", 4, "endGo before endSing"),
    ],
    features=("paper", "interleaving"),
)


def _p(name: str) -> Path:
    return PROGRAMS / name


SEQUENCE_ANSWER = [("a", (), "2"), ("b", (), "4"), ("c", (), "4")]
CHOICE_ANSWERS = [
    [("slow", (), "5"), ("finish", (), "6")],
    [("prepare", (), "1"), ("fast", (), "2"), ("finish", (), "3")],
]
PI_SORT_ANSWERS = [
    [("lift", ("medium",), "3"), ("rest", (), "4")],
    [("lift", ("large",), "5"), ("rest", (), "6")],
]
PI_RELATION_ANSWERS = [
    [("begin", ("j1",), "4"), ("end", ("j1",), "7")],
    [("begin", ("j2",), "1"), ("end", ("j2",), "3")],
]
IF_ELSE_ANSWER = [("knock", (), "2"), ("open", (), "3"), ("walk", (), "6")]
WHILE_ANSWER = [("tick", (), "2"), ("tick", (), "4"), ("tick", (), "6"), ("ring", (), "7")]


def _ticks(n: int) -> list[Step]:
    return [("tick", (), str(2 * i)) for i in range(1, n + 1)] + [("stop", (), str(2 * n))]


RECURSION_ANSWER = [("step", (), "3"), ("step", (), "5"), ("step", (), "6"), ("done", (), "6")]

OBJECT_STATE_ANSWER = [("look", ("b",), "1"), ("step", (), "2"), ("go", ("b",), "3"), ("step", (), "4"),
                       ("look", ("b",), "15")]
SMALL = [
    Case("sequence", _p("sequence.gol"), horizon=3, status="execution", best_makespan=Fraction(4), executions=1,
         answers=[SEQUENCE_ANSWER], valid=[SEQUENCE_ANSWER],
         invalid=[
             Invalid(swap(SEQUENCE_ANSWER, 2, 3), "mismatch", 2, "b and c swapped"),
             Invalid(duplicate(SEQUENCE_ANSWER, 2), "mismatch", 3, "b twice"),
             Invalid(SEQUENCE_ANSWER + [("a", (), "4")], "finished-early", 4, "an action appended"),
             Invalid(retime(SEQUENCE_ANSWER, 1, "1"), "constraint", 1, "a is at now + 1 = 2 (start is 1)"),
             Invalid(drop(SEQUENCE_ANSWER, 1), "mismatch", 1, "a dropped"),
         ],
         features=("sequence", "now", "start", "rigid")),
    Case("choice", _p("choice.gol"), horizon=3, status="execution", best_makespan=Fraction(3), executions=2,
         answers=CHOICE_ANSWERS, valid=CHOICE_ANSWERS,
         invalid=[
             Invalid([("fast", (), "3"), ("finish", (), "4")], "precondition", 1, "fast needs ready, which only prepare makes true"),
             Invalid([("slow", (), "5"), ("finish", (), "7")], "constraint", 2, "finish is at now + 1 = 6"),
             Invalid([("prepare", (), "1"), ("fast", (), "3"), ("finish", (), "4")], "constraint", 2, "fast is at now + 1 = 2"),
             Invalid([("slow", (), "5")], "unfinished", None, "finish missing"),
         ],
         features=("choice", "precondition", "rigid")),
    Case("pi_sort", _p("pi_sort.gol"), horizon=2, status="execution", best_makespan=Fraction(4), executions=2,
         answers=PI_SORT_ANSWERS, valid=PI_SORT_ANSWERS,
         invalid=[
             Invalid([("lift", ("small",), "1"), ("rest", (), "2")], "mismatch", 1, "small weighs 1 < 3: the test excludes it"),
             Invalid([("lift", ("big",), "1"), ("rest", (), "2")], "mismatch", 1, "big is not a Box"),
             Invalid([("lift", ("large",), "5"), ("lift", ("large",), "10")], "mismatch", 2, "the program rests after one lift"),
             Invalid([("lift", ("large",), "3"), ("rest", (), "4")], "constraint", 1, "large is lifted at now + weight = 5"),
         ],
         features=("pi-sort", "function", "rigid")),
    Case("pi_relation", _p("pi_relation.gol"), horizon=2, status="execution", best_makespan=Fraction(3), executions=2,
         answers=PI_RELATION_ANSWERS, valid=PI_RELATION_ANSWERS,
         invalid=[
             Invalid([("begin", ("j3",), "2"), ("end", ("j3",), "11")], "mismatch", 1, "j3 ends at 11 > 8: the test excludes it"),
             Invalid([("begin", ("j1",), "4"), ("end", ("j2",), "7")], "mismatch", 2, "ends a job it did not begin"),
             Invalid(PI_RELATION_ANSWERS[1] + [("end", ("j2",), "3")], "finished-early", 3, "ends j2 twice"),
             Invalid([("begin", ("j2",), "2"), ("end", ("j2",), "4")], "constraint", 1, "j2 begins at its release time 1"),
         ],
         features=("pi-relation", "rigid")),
    Case("real_pi", _p("real_pi.gol"), horizon=2, status="execution", best_makespan=Fraction(6), executions=1,
         answers=[[("load", (), "7/3"), ("ship", (), "6")]],
         valid=[[("load", (), "7/3"), ("ship", (), "6")], [("load", (), "5"), ("ship", (), "6")],
                [("load", (), "10"), ("ship", (), "21/2")], [("load", (), "7/3"), ("ship", (), "100")]],
         invalid=[
             Invalid([("load", (), "2"), ("ship", (), "6")], "constraint", 1, "3x >= 2 now + 7 needs x >= 7/3"),
             Invalid([("load", (), "3"), ("ship", (), "3")], "constraint", 2, "ship needs y >= 6"),
             Invalid([("load", (), "11"), ("ship", (), "12")], "constraint", 1, "x <= 10"),
             Invalid([("load", (), "10"), ("ship", (), "10")], "constraint", 2, "y - x >= 1/2"),
             Invalid([("load", (), "3"), ("ship", (), "6"), ("ship", (), "7")], "finished-early", 3, "ships twice"),
         ],
         features=("real-pi", "linear", "rational")),
    Case("lex_vs_makespan", _p("lex_vs_makespan.gol"), horizon=2, status="execution", best_makespan=Fraction(10), executions=1,
         answers=[[("a", (), "0"), ("b", (), "20")]],
         valid=[[("a", (), "0"), ("b", (), "20")], [("a", (), "10"), ("b", (), "10")], [("a", (), "5"), ("b", (), "15")],
                [("a", (), "19/2"), ("b", (), "21/2")]],
         invalid=[
             Invalid([("a", (), "15"), ("b", (), "5")], "time", 2,
                     "time goes backwards: b = 20 - x = 5 is what the program says, but 5 < 15"),
             Invalid([("a", (), "-1"), ("b", (), "21")], "constraint", 1, "x >= 0"),
             Invalid([("a", (), "4"), ("b", (), "15")], "constraint", 2, "b is at 20 - x = 16"),
         ],
         features=("real-pi", "lexicographic")),
    Case("if_else", _p("if_else.gol"), horizon=3, status="execution", best_makespan=Fraction(6), executions=1,
         answers=[IF_ELSE_ANSWER], valid=[IF_ELSE_ANSWER],
         invalid=[
             Invalid([("close", (), "1"), ("open", (), "2"), ("walk", (), "5")], "mismatch", 1, "the door is closed: else branch"),
             Invalid(replace(IF_ELSE_ANSWER, 3, ("knock", (), "3")), "mismatch", 3, "the door is open: then branch"),
             Invalid(retime(IF_ELSE_ANSWER, 3, "7"), "constraint", 3, "walk is at now + 3 = 6"),
         ],
         features=("if-else", "relational-fluent", "rigid")),
    Case("while_counter", _p("while_counter.gol"), horizon=4, status="execution", best_makespan=Fraction(7), executions=1,
         answers=[WHILE_ANSWER], valid=[WHILE_ANSWER],
         invalid=[
             Invalid(drop(WHILE_ANSWER, 3), "mismatch", 3, "only two ticks: the loop needs count = 3"),
             Invalid(WHILE_ANSWER[:3] + [("tick", (), "8"), ("ring", (), "9")], "mismatch", 4, "four ticks: the loop stops at 3"),
             Invalid(retime(WHILE_ANSWER, 4, "6"), "constraint", 4, "ring is at now + 1 = 7"),
         ],
         features=("while", "numeric-fluent", "rigid")),
    Case("star", _p("star.gol"), horizon=5, status="execution", best_makespan=Fraction(4), executions=3,
         answers=[_ticks(2), _ticks(3), _ticks(4)], valid=[_ticks(2), _ticks(3), _ticks(4)],
         invalid=[
             Invalid([("tick", (), "2"), ("stop", (), "2")], "mismatch", 2,
                     "one tick: the test count >= 2 fails, and the program can only tick again"),
             Invalid([("tick", (), "2"), ("tick", (), "4")], "unfinished", None, "stop missing"),
             Invalid([("tick", (), "2"), ("tick", (), "4"), ("stop", (), "5")], "constraint", 3, "stop is at now = 4"),
             Invalid([("tick", (), "2"), ("tick", (), "3"), ("stop", (), "3")], "constraint", 2, "a tick is 2 after the last one"),
             Invalid([("stop", (), "0")], "mismatch", 1, "no tick at all: count = 0"),
         ],
         features=("star", "numeric-fluent", "test", "rigid")),
    Case("recursion", _p("recursion.gol"), horizon=4, status="execution", best_makespan=Fraction(6), executions=1,
         answers=[RECURSION_ANSWER], valid=[RECURSION_ANSWER],
         invalid=[
             Invalid(RECURSION_ANSWER[:3], "unfinished", None, "done missing"),
             Invalid(swap(RECURSION_ANSWER, 2, 3), "constraint", 2, "the second step is at 3 + 2 = 5"),
         ],
         features=("recursion", "now", "rigid")),
    Case("no_execution", _p("no_execution.gol"), horizon=2, status="no-execution", best_makespan=None, executions=0,
         answers=[], valid=[],
         invalid=[
             Invalid([("work", ("t1",), "5"), ("work", ("t2",), "3")], "time", 2,
                     "t2's window [3, 4] lies before t1's [5, 6]: time would go backwards"),
             Invalid([("work", ("t2",), "3"), ("work", ("t1",), "5")], "precondition", 1, "t2 needs t1 finished first"),
             Invalid([], "unfinished", None, "nothing done"),
             Invalid([("work", ("t1",), "7"), ("work", ("t2",), "8")], "constraint", 1, "t1's window is [5, 6]"),
         ],
         features=("no-execution", "pi-relation", "universal", "implies")),
    Case("strict", _p("strict.gol"), horizon=2, status="execution", best_makespan=Fraction(5), executions=1,
         answers=[[("a", (), "3"), ("b", (), "5")]],
         valid=[[("a", (), "3"), ("b", (), "5")], [("a", (), "201/100"), ("b", (), "5")], [("a", (), "4"), ("b", (), "5")]],
         invalid=[
             Invalid([("a", (), "2"), ("b", (), "5")], "constraint", 1, "x > 2 is strict"),
             Invalid([("a", (), "5"), ("b", (), "5")], "constraint", 1, "x < 5 is strict"),
         ],
         features=("strict", "real-pi")),
    Case("fluent_time", _p("fluent_time.gol"), horizon=3, status="execution", best_makespan=Fraction(5), executions=1,
         answers=[[("buy", ("p",), "1"), ("buy", ("q",), "5"), ("use", (), "5")]],
         valid=[[("buy", ("p",), "1"), ("buy", ("q",), "5"), ("use", (), "5")],
                [("buy", ("p",), "2"), ("buy", ("q",), "5"), ("use", (), "5")],
                [("buy", ("p",), "1"), ("buy", ("q",), "7"), ("use", (), "7")]],
         invalid=[
             Invalid([("buy", ("q",), "1"), ("buy", ("q",), "5"), ("use", (), "5")], "precondition", 2,
                     "after q (6) the budget is 4 < cost(q)"),
             Invalid([("buy", ("p",), "1"), ("buy", ("q",), "3"), ("use", (), "3")], "constraint", 2,
                     "the last purchase must be at 5 or later"),
             Invalid([("buy", ("p",), "1/2"), ("buy", ("q",), "5"), ("use", (), "5")], "constraint", 1, "w >= 1"),
             Invalid([("buy", ("p",), "1"), ("buy", ("q",), "5"), ("use", (), "6")], "constraint", 3, "use is at last = 5"),
         ],
         features=("numeric-fluent", "functional-fluent", "pi-sort", "real-pi")),
    Case("guarded", _p("guarded.gol"), horizon=2, status="execution", best_makespan=Fraction(2), executions=1,
         answers=[[("arm", (), "1"), ("fire", (), "2")]], valid=[[("arm", (), "1"), ("fire", (), "2")]],
         invalid=[
             Invalid([("wait", (), "1"), ("fire", (), "2")], "test", 2, "after wait the test armed fails"),
             Invalid([("wait", (), "1")], "test", None, "after wait the test armed fails, at the end of the schedule"),
             Invalid([("arm", (), "1"), ("fire", (), "2"), ("fire", (), "3")], "finished-early", 3, "fires twice"),
         ],
         features=("choice", "test", "rigid")),
    # poss(a(...)) as a formula (issue 14): the precondition of a in the situation the test is in
    Case("poss_test", _p("poss_test.gol"), horizon=2, status="execution", best_makespan=Fraction(5), executions=1,
         answers=[[("enter", ("r2",), "4"), ("enter", ("r1",), "5")]],
         valid=[[("enter", ("r2",), "4"), ("enter", ("r1",), "5")]],
         invalid=[
             Invalid([("enter", ("r1",), "4"), ("enter", ("r1",), "5")], "mismatch", 1,
                     "r1's door is closed at 4, so poss(enter(r1, 4)) is false and the pi takes r2"),
             Invalid([("enter", ("r2",), "4"), ("wait", (), "5")], "mismatch", 2,
                     "poss(enter(r1, 5)) holds, so the if enters r1 and does not wait"),
             Invalid([("enter", ("r2",), "4"), ("enter", ("r1",), "6")], "constraint", 2, "the program says now + 1 = 5"),
             Invalid([("enter", ("r2",), "4")], "unfinished", None, "the if has not run"),
         ],
         features=("poss", "pi-sort", "if-else", "start", "rigid")),
    Case("poss_window", _p("poss_window.gol"), horizon=3, status="execution", best_makespan=Fraction(6), executions=2,
         # wait's precondition `not poss(enter(r1, t))` is `inside(r1)` or the time outside the window (t > 8 here):
         # one derivation each
         answers=[[("wait", (), "1"), ("enter", ("r1",), "5"), ("wait", (), "6")],
                  [("wait", (), "1"), ("enter", ("r1",), "5"), ("wait", (), "9")]],
         valid=[[("wait", (), "1"), ("enter", ("r1",), "5"), ("wait", (), "6")],
                [("wait", (), "1"), ("enter", ("r1",), "7"), ("wait", (), "9")],
                [("wait", (), "1"), ("enter", ("r1",), "8"), ("wait", (), "9")]],
         invalid=[
             Invalid([("wait", (), "1"), ("enter", ("r1",), "4"), ("wait", (), "9")], "constraint", 2,
                     "poss(enter(r1, t)) is r1's window 5 <= t <= 8"),
             Invalid([("wait", (), "6"), ("enter", ("r1",), "7"), ("wait", (), "9")], "constraint", 1,
                     "the program says now + 1 = 1 (and 6 is inside the window, where wait is impossible)"),
             Invalid([("wait", (), "1"), ("enter", ("r1",), "7"), ("wait", (), "7")], "constraint", 3, "u >= now + 1 = 8"),
         ],
         features=("poss", "real-pi", "test")),
    # conditional effects over a fluent and over the action's time (issue 14): a case split in the interpreter,
    # one action edge per case in the compiler
    Case("conditional_effects", _p("conditional_effects.gol"), horizon=3, status="execution", best_makespan=Fraction(5),
         executions=1, answers=[[("drop", ("vase",), "1"), ("fix", ("vase",), "2"), ("tick", (), "5")]],
         valid=[[("drop", ("vase",), "1"), ("fix", ("vase",), "2"), ("tick", (), "5")],
                [("drop", ("vase",), "1"), ("fix", ("vase",), "2"), ("tick", (), "7")]],
         invalid=[
             Invalid([("drop", ("box",), "1"), ("fix", ("vase",), "2"), ("tick", (), "5")], "precondition", 2,
                     "the box is not fragile: dropping it breaks nothing"),
             Invalid([("drop", ("vase",), "1"), ("fix", ("vase",), "2"), ("tick", (), "4")], "test", None,
                     "a tick before 5 does not make late true"),
         ],
         features=("conditional-effect", "pi-sort", "real-pi", "test")),
    # effects that read an object-valued fluent (a pattern argument, a value, a condition): one ground action
    # has different effects in different object states, and each action edge makes those of its own state
    Case("object_state_effects", _p("object_state_effects.gol"), horizon=5, status="execution",
         best_makespan=Fraction(15), executions=1, answers=[OBJECT_STATE_ANSWER], valid=[OBJECT_STATE_ANSWER],
         invalid=[
             Invalid([("look", ("b",), "1"), ("step", (), "2"), ("go", ("b",), "3"), ("step", (), "4"), ("look", ("b",), "6")],
                     "constraint", 5, "pos is 1 + dist(b) = 11 after the second step, so the look is at 4 + 11"),
             Invalid([("look", ("b",), "1"), ("step", (), "2"), ("step", (), "3")], "mismatch", 3,
                     "the robot must go to b before the second step"),
         ],
         features=("functional-fluent", "function", "conditional-effect", "test", "rigid")),
    # an exogenous action (issue 14): never performed offline; in a schedule (what happened) the world's
    # action, which the program reacts to (tests/test_checker.py and tests/test_monitor.py check such histories)
    Case("exogenous_alarm", _p("exogenous_alarm.gol"), horizon=2, status="execution", best_makespan=Fraction(5),
         executions=1, answers=[[("work", (), "2"), ("work", (), "5")]],
         valid=[[("work", (), "2"), ("work", (), "5")], [("work", (), "3"), ("work", (), "7")]],
         invalid=[
             Invalid([("alarm", (), "1"), ("work", (), "4")], "precondition", 2, "after the alarm work is impossible"),
             Invalid([("work", (), "2"), ("alarm", (), "3"), ("work", (), "6")], "mismatch", 3,
                     "after the alarm the if evacuates"),
             Invalid([("work", (), "2"), ("work", (), "5"), ("alarm", (), "4")], "time", 3,
                     "the world's action too is no earlier than now"),
             Invalid([("work", (), "2"), ("evacuate", (), "3")], "mismatch", 2, "no alarm: the if works"),
             Invalid([("work", (), "2"), ("alarm", (), "3")], "unfinished", None, "the program has still to evacuate"),
         ],
         features=("exogenous", "real-pi", "if-else", "test")),
]

CASES: list[Case] = [COFFEE, SINGING, *SMALL]
BY_ID = {c.id: c for c in CASES}

__all__ = ["Case", "Invalid", "CASES", "BY_ID", "KINDS", "to_schedule", "from_schedule", "load", "makespan",
           "COFFEE_PAPER", "COFFEE_SECOND", "sing"]


# ---------------------------------------------------------------------------------------------
# Cases added with the differential tests (tests/test_differential.py, tests/generators): programs in the
# shapes the generator draws, and in tests/cases/found/ the minimised failures it found. A found case whose
# bug is still open is listed in OPEN_BUGS; tests/test_differential.py runs the compiler on every found case
# (strict xfail while the bug is open), and every other layer's tests iterate over them like any case.
FOUND = Path(__file__).resolve().parent / "found"


def _move(place: str, time) -> Step:
    return ("move", (place,), str(time))


WINDOWS_ANSWERS = [
    [_move("at(a1)", 2), _move("at(a2)", 2), _move("home", 6)],
    [_move("at(a1)", 2), _move("home", 6)],
    [_move("at(a2)", 1), _move("at(a1)", 2), _move("home", 6)],
    [_move("at(a2)", 1), _move("home", 6)],
]

WINDOWS = Case(
    "windows", _p("windows.gol"), horizon=3, status="execution", best_makespan=Fraction(6), executions=4,
    answers=WINDOWS_ANSWERS,
    valid=WINDOWS_ANSWERS + [[_move("at(a2)", 3), _move("at(a1)", 4), _move("home", 8)],
                             [_move("at(a1)", 2), _move("at(a2)", 3), _move("home", 6)]],
    invalid=[
        Invalid([_move("at(a1)", 5), _move("home", 6)], "constraint", 1, "at(a1)'s window is [2, 4]"),
        Invalid([_move("home", 6)], "precondition", 1, "the robot is at home already (o != loc)"),
        Invalid([_move("at(a2)", 1), _move("at(a1)", 0), _move("home", 6)], "constraint", 2,
                "at(a1) at 0: before its window and before now = 1"),
        Invalid([_move("at(a2)", 1)], "unfinished", None, "the robot must end at home"),
        Invalid([_move("at(a2)", 1), _move("at(a2)", 2), _move("home", 6)], "precondition", 2,
                "at(a2) twice: each place is visited at most once (not seen(o))"),
        Invalid([_move("at(a1)", 3), _move("at(a2)", 2), _move("home", 6)], "time", 2,
                "both inside their windows, but time goes backwards from 3 to 2"),
    ],
    features=("pi-relation", "window", "real-pi", "constructor", "functional-fluent", "recursion", "negative-start"),
)

START_CHAIN = Case(
    "start_chain", FOUND / "start_chain.gol", horizon=2, status="execution", best_makespan=Fraction(2), executions=1,
    answers=[[("c", (), "2")]], valid=[[("c", (), "2")]],
    invalid=[
        Invalid([("a", (), "0"), ("b", (), "1")], "time", 1, "a(0) is before start(S0) = 1"),
        Invalid([("c", (), "1")], "constraint", 1, "c is at 2"),
        Invalid([], "unfinished", None, "nothing done"),
        Invalid([("c", (), "2"), ("a", (), "3")], "finished-early", 2, "the program ends after c"),
    ],
    features=("choice", "start", "rigid", "found"),
)

BACKWARDS_CHAIN = Case(
    "backwards_chain", FOUND / "backwards_chain.gol", horizon=3, status="execution", best_makespan=Fraction(5),
    executions=1, answers=[[("a", (), "1"), ("b", (), "5")]], valid=[[("a", (), "1"), ("b", (), "5")]],
    invalid=[
        Invalid([("a", (), "1"), ("a", (), "0"), ("a", (), "2")], "time", 2, "a(0) after a(1): time goes backwards"),
        Invalid([("a", (), "1"), ("b", (), "6")], "constraint", 2, "b is at 5"),
        Invalid([("a", (), "1")], "unfinished", None, "one of the branches must follow"),
        Invalid([("a", (), "1"), ("b", (), "5"), ("a", (), "6")], "finished-early", 3, "the program ends after b"),
    ],
    features=("choice", "rigid", "found"),
)

VACUOUS_QUANTIFIER = Case(
    "vacuous_quantifier", FOUND / "vacuous_quantifier.gol", horizon=3, status="execution", best_makespan=Fraction(2),
    executions=1, answers=[[("go", (), "1"), ("stop", (), "2")]], valid=[[("go", (), "1"), ("stop", (), "2")]],
    invalid=[
        Invalid([("go", (), "1"), ("stop", (), "2"), ("go", (), "3")], "precondition", 3,
                "go needs all v: A (on), which is on, and stop made it false"),
        Invalid([("go", (), "1"), ("stop", (), "3")], "constraint", 2, "stop is at now + 1 = 2"),
        Invalid([("stop", (), "2")], "mismatch", 1, "the program starts with go"),
        Invalid([("go", (), "1")], "unfinished", None, "stop missing"),
    ],
    features=("universal", "rigid", "found"),
)

RECURSION_PARAMETER_ANSWERS = [[("a", (), "0"), ("b", (), "0")], [("a", (), "0"), ("a", (), "4"), ("b", (), "4")]]

RECURSION_PARAMETER = Case(
    "recursion_parameter", _p("recursion_parameter.gol"), horizon=3, status="execution", best_makespan=Fraction(0),
    executions=2, answers=RECURSION_PARAMETER_ANSWERS, valid=RECURSION_PARAMETER_ANSWERS,
    invalid=[
        Invalid([("a", (), "0"), ("a", (), "3"), ("b", (), "3")], "constraint", 2, "the second a is at T + 4 = 4"),
        Invalid([("a", (), "0"), ("b", (), "1")], "constraint", 2, "b is at now = 0"),
        Invalid([("a", (), "0"), ("a", (), "4")], "unfinished", None, "b missing"),
        Invalid([("b", (), "0")], "mismatch", 1, "the program starts with a"),
    ],
    features=("recursion", "numeric-parameter", "rigid"),
)

def _c(n: int) -> list[Step]:
    """b at 1, n - 1 loop iterations c(now) at 1, then c at 2."""
    return [("b", (), "1")] + [("c", (), "1")] * (n - 1) + [("c", (), "2")]


DEEPENING_LOOP = Case(
    "deepening_loop", FOUND / "deepening_loop.gol", horizon=4, status="execution", best_makespan=Fraction(2),
    executions=4, answers=[[("a", (), "10")], _c(1), _c(2), _c(3)], valid=[[("a", (), "10")], _c(1), _c(3)],
    invalid=[
        Invalid([("b", (), "1"), ("c", (), "2"), ("c", (), "2")], "finished-early", 3, "the program ends after c(2)"),
        Invalid([("b", (), "1"), ("c", (), "3")], "constraint", 2, "the last c is at 2"),
        Invalid([("b", (), "1"), ("c", (), "1"), ("c", (), "3")], "constraint", 3,
                "a loop's c is at now = 1, the last one at 2"),
        Invalid([("a", (), "10"), ("c", (), "10")], "finished-early", 2, "a(10) is a whole branch"),
    ],
    features=("choice", "star", "now", "rigid", "found"),
)

SCALED_NOW_ANSWER = [("a", (), str(2 ** k - 1)) for k in range(1, 8)]
SCALED_NOW = Case(
    "scaled_now", FOUND / "scaled_now.gol", horizon=7, status="execution", best_makespan=Fraction(127),
    executions=1, answers=[SCALED_NOW_ANSWER], valid=[SCALED_NOW_ANSWER],
    invalid=[
        Invalid(retime(SCALED_NOW_ANSWER, 2, "2"), "constraint", 2, "the second a is at 2 * 1 + 1 = 3"),
        Invalid(SCALED_NOW_ANSWER[:6], "unfinished", None, "the seventh a missing"),
        Invalid(retime(SCALED_NOW_ANSWER, 7, "6"), "constraint", 7, "the last a is at 2 * 63 + 1 = 127, not before now"),
    ],
    features=("now", "rigid", "found"),
)

UNDEFINED_IN_DISJUNCT_ANSWER = [("lift", ("small",), "1")]
PRUNING_ULP_B = [("a", (), "1000000001/10"), ("b", (), "1000000003/10")]
PRUNING_ULP_C = [("a", (), "1000000001/10"), ("c", (), "1000000051/10")]
PRUNING_ULP = Case(
    "pruning_ulp", FOUND / "pruning_ulp.gol", horizon=2, status="execution", best_makespan=Fraction(1000000003, 10),
    executions=2, answers=[PRUNING_ULP_B, PRUNING_ULP_C], valid=[PRUNING_ULP_B, PRUNING_ULP_C],
    invalid=[
        Invalid([("a", (), "1000000001/10"), ("b", (), "1000000004/10")], "constraint", 2, "b is at now + 0.2"),
        Invalid([("a", (), "1000000002/10"), ("b", (), "1000000004/10")], "constraint", 1, "a is at start + 0.1"),
    ],
    features=("start", "choice", "precondition", "rigid", "found"),
)
UNDEFINED_IN_DISJUNCT = Case(
    "undefined_in_disjunct", FOUND / "undefined_in_disjunct.gol", horizon=1, status="execution",
    best_makespan=Fraction(1), executions=1, answers=[UNDEFINED_IN_DISJUNCT_ANSWER], valid=[UNDEFINED_IN_DISJUNCT_ANSWER],
    invalid=[
        Invalid([("lift", ("large",), "1")], "precondition", 1, "heavy(weight(large)) holds, but lift needs b = small"),
        Invalid([("lift", ("small",), "2")], "constraint", 1, "lift is at 1"),
    ],
    features=("function", "rigid", "found"),
)

MARGIN_ATTAINED = Case(
    "margin_attained", FOUND / "margin_attained.gol", horizon=1, status="execution", best_makespan=Fraction(5),
    executions=2, answers=[[("a", (), "5")], [("b", (), "100001/20000")]],
    valid=[[("a", (), "5")], [("a", (), "500001/100000")], [("b", (), "100001/20000")]],
    invalid=[
        Invalid([("a", (), "100001/20000")], "constraint", 1, "a is before 5.00005 (strict)"),
        Invalid([("b", (), "5")], "constraint", 1, "b is at 5.00005 or later"),
        Invalid([("a", (), "4")], "constraint", 1, "a is at 5 or later"),
    ],
    features=("choice", "strict", "real-pi", "found"),
)

MARGIN_INFIMUM = Case(
    "margin_infimum", FOUND / "margin_infimum.gol", horizon=1, status="execution", best_makespan=Fraction(5),
    executions=2, answers=[[("a", (), "6")], [("b", (), "100001/20000")]], attained=False,
    valid=[[("a", (), "6")], [("a", (), "500001/100000")], [("b", (), "100001/20000")]],
    invalid=[
        Invalid([("a", (), "5")], "constraint", 1, "a is after 5 (strict)"),
        Invalid([("b", (), "5")], "constraint", 1, "b is at 5.00005 or later"),
    ],
    features=("choice", "strict", "real-pi", "found"),
)

MARGIN_TIE = Case(
    "margin_tie", FOUND / "margin_tie.gol", horizon=1, status="execution", best_makespan=Fraction(5),
    executions=2, answers=[[("a", (), "6")], [("b", (), "5")]],
    valid=[[("a", (), "6")], [("a", (), "500001/100000")], [("b", (), "5")]],
    invalid=[
        Invalid([("a", (), "5")], "constraint", 1, "a is after 5 (strict)"),
        Invalid([("b", (), "500001/100000")], "constraint", 1, "b is before 5.00001 (strict)"),
    ],
    features=("choice", "strict", "real-pi", "found"),
)

MARGIN_HIDDEN = Case(
    "margin_hidden", FOUND / "margin_hidden.gol", horizon=1, status="execution", best_makespan=Fraction(0),
    executions=1, answers=[[("act0", (), "0")]],
    valid=[[("act0", (), "0")]],
    invalid=[
        Invalid([("act0", (), "1")], "constraint", 1, "act0's time is now (0), the test's window is about x0, not it"),
    ],
    features=("strict", "real-pi", "found"),
)
MARGIN_HIDDEN_OPEN = Case(
    "margin_hidden_open", FOUND / "margin_hidden_open.gol", horizon=2, status="execution", best_makespan=Fraction(7),
    executions=1, answers=[[("act0", (), "98305/32768"), ("act1", (), "917505/131072")]], attained=False,
    valid=[[("act0", (), "98305/32768"), ("act1", (), "917505/131072")], [("act0", (), "300001/100000"), ("act1", (), "7000001/1000000")]],
    invalid=[
        Invalid([("act0", (), "3"), ("act1", (), "917505/131072")], "constraint", 1, "act0 is after now + 3 (strict)"),
        Invalid([("act0", (), "98305/32768"), ("act1", (), "7")], "constraint", 2, "act1 is after 7 (strict)"),
        Invalid([("act0", (), "98305/32768"), ("act1", (), "71/10")], "constraint", 2, "act1 is before 7.00001"),
    ],
    features=("strict", "real-pi", "found"),
)
FOUND_CASES: list[Case] = [PRUNING_ULP, START_CHAIN, BACKWARDS_CHAIN, VACUOUS_QUANTIFIER, DEEPENING_LOOP, SCALED_NOW, MARGIN_ATTAINED,
                           MARGIN_INFIMUM, MARGIN_TIE, UNDEFINED_IN_DISJUNCT, MARGIN_HIDDEN,
                           MARGIN_HIDDEN_OPEN]
_CHAIN_BUG = ("BUG: `tgolc compile` appears to require only the last action of a chain (actions with no choice point between "
              "them) to be no earlier than now, not the first: {}, and the exact re-timing cannot execute that "
              "sequence (internal error: the MILP chose an action sequence that the reference semantics cannot "
              "execute). Expected {}")
OPEN_BUGS: dict[str, str] = {}  # fixed: every action of a chain, the first too, is no earlier than now
_FIXED = {"start_chain": _CHAIN_BUG, "backwards_chain": _CHAIN_BUG}

# coffee.gol with sue's window moved out of reach (examples/coffee_late.gol): she wants her coffee by 8, the
# robot starts at 1 and her office is 15 from the machine. The least relaxation (tgolc compile --explain): 8 more
# on her window, and then this schedule (makespan 130).
SUE_BY_16 = (_delivery("sue", 1, 15) + _delivery("joe", 80, 10) + _delivery("bill", 100, 8)
             + _delivery("mary", 120, 10, back=False))
COFFEE_WINDOW_MISSED = Case(
    "coffee_late", EXAMPLES / "coffee_late.gol", horizon=22, status="no-execution", best_makespan=None, executions=0,
    answers=[], valid=[],
    invalid=[
        Invalid(SUE_BY_16, "constraint", 1,
                "sue first, from 1: her coffee arrives at 16, after her window [0, 8]; a pickup at 1 fits no one else"),
        Invalid(SUE_BY_16[6:] , "unfinished", None, "joe, bill and mary served in their windows, sue never"),
    ],
    features=("paper", "no-execution", "pi-relation", "real-pi", "recursion", "now"),
)

CASES += [WINDOWS, RECURSION_PARAMETER, *FOUND_CASES, COFFEE_WINDOW_MISSED]  # the corpus, appended
BY_ID.update({c.id: c for c in (WINDOWS, RECURSION_PARAMETER, *FOUND_CASES, COFFEE_WINDOW_MISSED)})
__all__ += ["FOUND_CASES", "OPEN_BUGS"]

# ---------------------------------------------------------------------------------------------
# ConGolog's concurrency (De Giacomo, Lesperance and Levesque, AIJ 2000), worked out from its Trans
# and Final: the interpreter runs them, and the compiler compiles them (tests/test_concurrency.py)
CONC_ANSWERS = [
    [("a", (), "1"), ("b", (), "3"), ("c", (), "3")],
    [("a", (), "1"), ("c", (), "2"), ("b", (), "3")],
    [("c", (), "2"), ("a", (), "2"), ("b", (), "3")],
]
CONC_INTERLEAVE = Case(
    "conc_interleave", _p("conc_interleave.gol"), horizon=3, status="execution", best_makespan=Fraction(3),
    executions=3, answers=CONC_ANSWERS,
    valid=[*CONC_ANSWERS, [("a", (), "1"), ("c", (), "5"), ("b", (), "6")]],
    invalid=[
        Invalid([("b", (), "3"), ("a", (), "3"), ("c", (), "3")], "mismatch", 1, "b before a: the left branch is a; b"),
        Invalid([("a", (), "1"), ("c", (), "1"), ("b", (), "3")], "constraint", 2, "c is at 2 at the earliest"),
        Invalid([("a", (), "1"), ("b", (), "3")], "unfinished", None, "the right branch never acts: c is missing"),
        Invalid([*CONC_ANSWERS[0], ("c", (), "4")], "finished-early", 4, "c twice: each branch has one c"),
        Invalid([("c", (), "2"), ("a", (), "1"), ("b", (), "3")], "time", 2, "a at 1 after c at 2: time goes backwards"),
    ],
    features=("concurrency",),
)
PCONC_ANSWER = [("b", (), "1"), ("a", (), "2"), ("a", (), "4"), ("c", (), "4")]
PCONC = Case(
    "pconc", _p("pconc.gol"), horizon=4, status="execution", best_makespan=Fraction(4), executions=1,
    answers=[PCONC_ANSWER], valid=[PCONC_ANSWER, retime(PCONC_ANSWER, 4, "9")],
    invalid=[
        Invalid([("b", (), "1"), ("c", (), "1"), ("a", (), "2"), ("a", (), "4")], "mismatch", 2,
                "c while the high-priority branch can do a(2): the low branch must wait"),
        Invalid([("a", (), "2"), ("b", (), "2"), ("a", (), "4"), ("c", (), "4")], "precondition", 1,
                "a before b: a needs ready, which only b makes true"),
        Invalid(PCONC_ANSWER[:3], "unfinished", None, "the low branch's c is missing"),
    ],
    features=("concurrency", "prioritised"),
)
INTERRUPTS_ANSWER = [("charge", (), "1"), ("work", ("j1",), "3"), ("work", ("j2",), "5")]
INTERRUPTS = Case(
    "interrupts", _p("interrupts.gol"), horizon=4, status="execution", best_makespan=Fraction(5), executions=1,
    answers=[INTERRUPTS_ANSWER], valid=[INTERRUPTS_ANSWER],
    invalid=[
        Invalid(swap(INTERRUPTS_ANSWER, 1, 2), "mismatch", 1,
                "work before charge: the charging interrupt has the higher priority and fires first (low holds)"),
        Invalid(INTERRUPTS_ANSWER[:2], "unfinished", None, "j2 is never done: its interrupt can still fire"),
        Invalid([*INTERRUPTS_ANSWER, ("charge", (), "6")], "finished-early", 4,
                "a second charge: low is false, no interrupt can fire, the interrupts have stopped"),
    ],
    features=("concurrency", "interrupts", "pi-relation"),
)
# A register bound to `now` in one branch, summed with a wait that branch picks, kept across the other
# branch's step: the rows t + w >= c relate two registers with one sign, and the time bound is proven
# through the sum (compiler/passes/timebounds.py, "Register sums"; docs/encoding.md, section 1e)
REGISTER_WINDOW_ANSWER = [("a", (), "2"), ("b", (), "20"), ("act", (), "20")]
CONC_REGISTER_WINDOW = Case(
    "conc_register_window", _p("conc_register_window.gol"), horizon=3, status="execution",
    best_makespan=Fraction(20), executions=1, answers=[REGISTER_WINDOW_ANSWER],
    valid=[REGISTER_WINDOW_ANSWER],
    invalid=[
        Invalid([("a", (), "2"), ("b", (), "21"), ("act", (), "21")], "constraint", 3,
                "act at t + w = 21 is past the window's end 20 that the robot's test fixed before b"),
        Invalid([("a", (), "2"), ("act", (), "20"), ("b", (), "20")], "precondition", 2, "act needs ready, which only b makes true"),
    ],
    features=("concurrency", "now"),
)
REGISTER_LATE_ANSWER = [("a", (), "1"), ("b", (), "100"), ("act", (), "100")]
CONC_REGISTER_LATE = Case(
    "conc_register_late", _p("conc_register_late.gol"), horizon=3, status="execution",
    best_makespan=Fraction(100), executions=1, answers=[REGISTER_LATE_ANSWER],
    valid=[REGISTER_LATE_ANSWER, [("a", (), "1"), ("b", (), "100"), ("act", (), "250")]],
    invalid=[
        Invalid([("a", (), "1"), ("b", (), "100"), ("act", (), "99")], "time", 3, "act at 99 after b at 100"),
        Invalid([("a", (), "1"), ("b", (), "99"), ("act", (), "99")], "constraint", 2, "b's pi needs s >= 100"),
    ],
    features=("concurrency", "now"),
)
CONCURRENT_CASES: list[Case] = [CONC_INTERLEAVE, PCONC, INTERRUPTS, CONC_REGISTER_WINDOW, CONC_REGISTER_LATE]
CASES += CONCURRENT_CASES
BY_ID.update({c.id: c for c in CONCURRENT_CASES})
__all__ += ["CONCURRENT_CASES"]

# Numeric action arguments besides the time (issue 14, item 1). Those grounding computes the compiler
# substitutes (numeric_args_computed); those over unknowns (a pi over reals: numeric_args, numargs_*)
# are terms over the MILP's columns (compiler/passes/numargs.py; tests/test_numargs.py)
NUMARGS_ANSWER = [("drive", ("mine", "4"), "1"), ("refuel", ("3",), "4"), ("drive", ("depot", "4"), "5")]
NUMERIC_ARGS = Case(
    "numeric_args", _p("numeric_args.gol"), horizon=3, status="execution", best_makespan=Fraction(5),
    executions=1, answers=[NUMARGS_ANSWER],
    valid=[NUMARGS_ANSWER,
           [("drive", ("mine", "4"), "1"), ("refuel", ("7/2",), "9/2"), ("drive", ("depot", "4"), "11/2")],
           [("drive", ("mine", "4"), "1"), ("refuel", ("9",), "10"), ("drive", ("depot", "4"), "11")]],
    invalid=[
        Invalid([("drive", ("mine", "4"), "1"), ("refuel", ("2",), "3"), ("drive", ("depot", "4"), "4")],
                "constraint", 3, "fuel 1 + 2 = 3 is below the distance 4: drive's precondition d <= fuel"),
        Invalid([("drive", ("mine", "4"), "1"), ("refuel", ("3",), "5"), ("drive", ("depot", "4"), "6")],
                "constraint", 2, "refuel(q) happens at now + q = 4"),
        Invalid([("drive", ("mine", "4"), "1"), ("refuel", ("10",), "11"), ("drive", ("depot", "4"), "12")],
                "constraint", 2, "refuel's precondition fuel + q <= 10: 1 + 10 > 10"),
        Invalid([("drive", ("mine", "3"), "1"), ("refuel", ("3",), "4"), ("drive", ("depot", "4"), "5")],
                "mismatch", 1, "the argument is computed: dist(depot, mine) = 4, not 3"),
        Invalid([("drive", ("mine", "4"), "1"), ("refuel", ("three",), "4"), ("drive", ("depot", "4"), "5")],
                "mismatch", 2, "the numeric argument is no number"),
        Invalid([("drive", ("mine", "4"), "1"), ("refuel", ("3",), "4"), ("drive", ("depot", "5"), "5")],
                "mismatch", 3, "dist(mine, depot) = 4, not 5"),
        Invalid([("drive", ("mine", "4"), "1"), ("refuel", ("3",), "4")], "unfinished", None, "the drive back is missing"),
    ],
    features=("numeric-args", "numeric-args-unknown", "real-pi", "linear"),
)
COMPUTED_DIRECT = [("drive", ("mine", "5"), "5")]
COMPUTED_PORT = [("drive", ("port", "3"), "3"), ("refuel", ("4",), "4"), ("drive", ("mine", "2"), "6")]
NUMERIC_ARGS_COMPUTED = Case(
    "numeric_args_computed", _p("numeric_args_computed.gol"), horizon=3, status="execution",
    best_makespan=Fraction(5), executions=2, answers=[COMPUTED_DIRECT, COMPUTED_PORT],
    valid=[COMPUTED_DIRECT, COMPUTED_PORT],
    invalid=[
        Invalid([("drive", ("mine", "4"), "5")], "mismatch", 1, "the distance is dist(depot, mine) = 5"),
        Invalid([("drive", ("port", "3"), "3"), ("refuel", ("2",), "4"), ("drive", ("mine", "2"), "6")],
                "mismatch", 2, "fill(2) refuels 2 * 2 = 4"),
        Invalid([("drive", ("port", "3"), "4"), ("refuel", ("4",), "5"), ("drive", ("mine", "2"), "7")],
                "constraint", 1, "go(port) drives at now + dist(depot, port) = 3"),
        Invalid([("drive", ("port", "3"), "3"), ("refuel", ("4",), "4")], "unfinished", None, "the drive to the mine is missing"),
        Invalid([*COMPUTED_DIRECT, ("refuel", ("4",), "6")], "finished-early", 2, "the direct way does not refuel"),
    ],
    features=("numeric-args", "function", "functional-fluent", "rigid"),
)
FUEL_ANSWER = [("drive", ("6",), "3"), ("walk", ("4",), "7")]
NUMARGS_FUEL = Case(
    "numargs_fuel", _p("numargs_fuel.gol"), horizon=2, status="execution", best_makespan=Fraction(5),
    executions=1, answers=[FUEL_ANSWER],
    valid=[FUEL_ANSWER, [("drive", ("10",), "5"), ("walk", ("0",), "5")], [("drive", ("8",), "4"), ("walk", ("2",), "6")]],
    invalid=[
        Invalid([("drive", ("6",), "4"), ("walk", ("4",), "8")], "constraint", 1, "drive(d) happens at now + d / 2 = 3"),
        Invalid([("drive", ("5",), "5/2"), ("walk", ("4",), "13/2")], "constraint", 2, "pos = 9 is short of 10 (a test over the arguments)"),
        Invalid([("drive", ("5",), "5/2"), ("walk", ("5",), "15/2")], "constraint", 2, "walk's precondition w <= 4"),
        Invalid([("drive", ("16",), "8"), ("walk", ("0",), "8")], "constraint", 1, "drive's precondition 2 d <= fuel = 30"),
        Invalid([("drive", ("10",), "5")], "unfinished", None, "the walk is missing"),
    ],
    features=("numeric-args", "numeric-args-unknown", "real-pi", "numeric-fluent", "lexicographic", "linear"),
)
WINDOW_ONE = [("arrive", (), "1"), ("load", ("6",), "3")]
WINDOW_TWO = [("arrive", (), "1"), ("load", ("3",), "2"), ("load", ("3",), "3")]
NUMARGS_WINDOW = Case(
    "numargs_window", _p("numargs_window.gol"), horizon=3, status="execution", best_makespan=Fraction(3),
    executions=2, answers=[WINDOW_ONE, WINDOW_TWO],
    valid=[WINDOW_ONE, WINDOW_TWO, [("arrive", (), "1"), ("load", ("15",), "6")],
           [("arrive", (), "1"), ("load", ("1",), "2"), ("load", ("5",), "11/3")]],
    invalid=[
        Invalid([("arrive", (), "1"), ("load", ("6",), "5/2")], "constraint", 2, "q <= 3 (t - now) = 9/2"),
        Invalid([("arrive", (), "1"), ("load", ("18",), "7")], "constraint", 2, "the dock closes at 6"),
        Invalid([("arrive", (), "1"), ("load", ("3",), "2")], "unfinished", None,
                "cargo 3 is short of 6: the program can only go on with a second load"),
        Invalid([("arrive", (), "1"), ("load", ("1/2",), "2"), ("load", ("6",), "4")], "constraint", 2,
                "load's precondition q >= 1"),
    ],
    features=("numeric-args", "numeric-args-unknown", "real-pi", "choice", "window", "linear"),
)
NUMARGS_INFEASIBLE = Case(
    "numargs_infeasible", _p("numargs_infeasible.gol"), horizon=2, status="no-execution", best_makespan=None,
    executions=0, answers=[],
    invalid=[
        Invalid([("arrive", (), "1"), ("load", ("16",), "6")], "constraint", 2, "16 > 2 (6 - 1)"),
        Invalid([("arrive", (), "1"), ("load", ("10",), "6")], "constraint", 2, "the test q >= 16 before the load"),
    ],
    features=("numeric-args", "numeric-args-unknown", "real-pi", "window", "linear"),
)
NUMARGS_CASES = [NUMERIC_ARGS, NUMERIC_ARGS_COMPUTED, NUMARGS_FUEL, NUMARGS_WINDOW, NUMARGS_INFEASIBLE]
CASES += NUMARGS_CASES
BY_ID.update({c.id: c for c in NUMARGS_CASES})
__all__ += ["NUMERIC_ARGS", "NUMERIC_ARGS_COMPUTED", "NUMARGS_CASES"]

# ---------------------------------------------------------------------------------------------
# Non-tail recursion deeper than 64 return frames (issue 14, item 1): the compiler grounds the return
# stack as deep as an execution within the horizon can reach (compiler/passes/ground.py)
DEEP_RECURSION_ANSWER = [("a", (), str(i)) for i in range(1, 101)] + [("b", (), "100")] * 100


def _deep_stack(k: int) -> list[Step]:
    """q as b^k a c^k: b at 1..k, a at k, the c's 2 apart from k + 2 to 3k."""
    return [("b", (), str(i)) for i in range(1, k + 1)] + [("a", (), str(k))] + \
        [("c", (), str(k + 2 * i)) for i in range(1, k + 1)]


DEEP_STACK_ANSWERS = [_deep_stack(k) for k in range(65, 70)]  # 3k >= 195, and 2k + 1 <= 140

DEEP_CASES = [
    Case("deep_recursion", _p("deep_recursion.gol"), horizon=200, status="execution", best_makespan=Fraction(100),
         executions=1, answers=[DEEP_RECURSION_ANSWER], valid=[DEEP_RECURSION_ANSWER],
         invalid=[
             Invalid(DEEP_RECURSION_ANSWER[:-1], "unfinished", None, "the last return's b missing"),
             Invalid(drop(DEEP_RECURSION_ANSWER, 100), "mismatch", 100, "99 a's, then the 100th level's b: "
                     "p(1) cannot end, and ?(n = 0) fails at n = 1"),
             Invalid(retime(DEEP_RECURSION_ANSWER, 101, "101"), "constraint", 101, "the innermost b is at now = 100"),
         ],
         features=("recursion", "deep-stack", "now", "rigid")),
    Case("deep_stack", _p("deep_stack.gol"), horizon=140, status="execution", best_makespan=Fraction(195),
         executions=5, answers=DEEP_STACK_ANSWERS, valid=DEEP_STACK_ANSWERS,
         invalid=[
             Invalid(_deep_stack(64), "test", None, "3 * 64 = 192 < 195"),
             Invalid(retime(_deep_stack(65), 67, "68"), "constraint", 67, "the first c is at now + 2 = 67"),
             Invalid(_deep_stack(65)[:-1], "unfinished", None, "the last c missing"),
         ],
         features=("recursion", "deep-stack", "now", "test", "rigid")),
]
CASES += DEEP_CASES
BY_ID.update({c.id: c for c in DEEP_CASES})
__all__ += ["DEEP_CASES"]

# the cases `tgolc compile` compiles: every case (the concurrent ones and those with numeric arguments
# over unknowns too, issue 14 items 1 and 2); the compiler's tests iterate these
COMPILED_CASES: list[Case] = list(CASES)
__all__ += ["COMPILED_CASES"]
