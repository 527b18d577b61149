"""`tgolc interpret` against the paper's interpreter under SWI-Prolog, on the same coffee instances.

    python -m tgolc.benchmarks.peers.interpreters [--sizes 8 10 12 14 16] [--seeds 3] [--timeout 60] [--out FILE.md]

For each N and seed, benchmarks/generators/coffee.py writes a coffee instance (N people, random
windows, random fact order), benchmarks/peers/coffee_facts.py writes the same instance as facts
of the Prolog port (prolog/coffee.pl), and both interpreters compute their first answer, each as
a process of its own, one after the other (alternating which goes first), each with the same hard
timeout: `python -m tgolc interpret --json` and `swipl prolog/run.pl -- prolog/coffee.pl FACTS`.
Seconds are whole processes, start-up included (process to process, as a user runs them).
The two first answers must be the same schedule: the same actions with the same arguments in the
same order, and the same times (tgolc's are exact; clpr's are floats, equal within 1e-6).

Prints (or writes to --out) one Markdown table per instance and a summary per N, with the machine
and its load. Exit status 0; 1 when two answers differ; 0 with a message when swipl is not
installed (the peer is optional: Debian `apt-get install swi-prolog-nox`).
"""
from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from tgolc.benchmarks.generators.coffee import write as write_instance
from tgolc.benchmarks.peers.coffee_facts import facts
from tgolc.benchmarks.peers.common import Timed, machine_line, median_or_bound, run_timed, seconds, table, write_output
from tgolc.compiler.errors import TgolcError

PROLOG = Path(__file__).resolve().parent / "prolog"
TIME_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Step:
    name: str
    args: tuple[str, ...]
    time: Fraction | float


@dataclass(frozen=True)
class Answer:
    """One interpreter's first answer: its steps (None: no answer), the process time, and what
    went wrong if it did not finish normally."""

    steps: tuple[Step, ...] | None
    seconds: float  # math.inf: killed at the timeout
    error: str | None = None


def swipl() -> str | None:
    return shutil.which("swipl")


def _args(text: str) -> tuple[str, ...]:
    return tuple(a.replace(" ", "") for a in text)


def read_tgolc(run: Timed) -> Answer:
    """`tgolc interpret --json` output -> Answer."""
    if run.timed_out:
        return Answer(None, math.inf)
    if run.returncode != 0:
        return Answer(None, run.seconds, f"tgolc exited {run.returncode}: {run.stderr.strip()[-300:]}")
    doc = json.loads(run.stdout)
    if doc.get("status") != "execution":
        return Answer(None, run.seconds)
    steps = tuple(Step(a["name"], _args(a["args"]), Fraction(a["time"])) for a in doc["actions"])
    return Answer(steps, run.seconds)


def read_prolog(run: Timed) -> Answer:
    """prolog/run.pl output (action/answer/seconds lines, tab-separated) -> Answer."""
    if run.timed_out:
        return Answer(None, math.inf)
    lines = [l.split("\t") for l in run.stdout.splitlines() if l.strip()]
    answer = next((l[1] for l in lines if l[0] == "answer"), None)
    if run.returncode != 0 or answer is None:
        return Answer(None, run.seconds, f"swipl exited {run.returncode}: {run.stderr.strip()[-300:]}")
    if answer != "yes":
        return Answer(None, run.seconds)
    steps = tuple(Step(l[1], _args(l[2:-1]), float(l[-1])) for l in lines if l[0] == "action")
    return Answer(steps, run.seconds)


def difference(a: tuple[Step, ...] | None, b: tuple[Step, ...] | None) -> str | None:
    """Where two first answers differ (None: the same schedule, or both without an answer)."""
    if a is None or b is None:
        return None if a is b else f"only {'tgolc' if b is None else 'swipl'} found an answer"
    for k, (x, y) in enumerate(zip(a, b), start=1):
        if (x.name, x.args) != (y.name, y.args):
            return f"step {k}: {x.name}{x.args} against {y.name}{y.args}"
        if abs(float(x.time) - float(y.time)) > TIME_TOLERANCE * max(1.0, abs(float(x.time))):
            return f"step {k} ({x.name}): time {x.time} against {y.time}"
    if len(a) != len(b):
        return f"{len(a)} actions against {len(b)}"
    return None


@dataclass(frozen=True)
class Row:
    n: int
    seed: int
    tgolc: Answer
    prolog: Answer
    timeout: float

    @property
    def verdict(self) -> str:
        for who, ans in (("tgolc", self.tgolc), ("swipl", self.prolog)):
            if ans.error:
                return f"ERROR ({who}): {ans.error}"
        if math.isinf(self.tgolc.seconds) or math.isinf(self.prolog.seconds):
            return "not compared (timeout)"
        diff = difference(self.tgolc.steps, self.prolog.steps)
        if diff:
            return f"DIFFERENT: {diff}"
        return "same schedule" if self.tgolc.steps is not None else "same (no answer)"

    @property
    def ratio(self) -> tuple[float | None, bool]:
        """tgolc seconds / swipl seconds, and whether it is only a lower bound (tgolc was killed
        at the timeout); None when swipl was killed (nothing to compare with)."""
        t, p = self.tgolc.seconds, self.prolog.seconds
        if math.isinf(p):
            return None, False
        if math.isinf(t):
            return self.timeout / p, True
        return t / p, False


def first_answers(gol: Path, facts_pl: Path, timeout: float, prolog_first: bool = False) -> tuple[Answer, Answer]:
    """(tgolc's, swipl's) first answer for one instance, given as .gol and as Prolog facts."""
    runs = {"tgolc": lambda: run_timed([sys.executable, "-m", "tgolc", "interpret", "--json", str(gol)], timeout),
            "swipl": lambda: run_timed([swipl(), str(PROLOG / "run.pl"), "--", str(PROLOG / "coffee.pl"),
                                        str(facts_pl)], timeout)}
    order = ("swipl", "tgolc") if prolog_first else ("tgolc", "swipl")
    done = {who: runs[who]() for who in order}
    return read_tgolc(done["tgolc"]), read_prolog(done["swipl"])


def measure(n: int, seed: int, workdir: Path, timeout: float, prolog_first: bool) -> Row:
    gol = write_instance(n, seed, "feasible", workdir)
    pl = gol.with_suffix(".pl")
    pl.write_text(facts(gol))
    return Row(n, seed, *first_answers(gol, pl, timeout, prolog_first), timeout)


def _ratio(value: float | None, bound: bool) -> str:
    if value is None:
        return "n/a"
    return f"{'> ' if bound else ''}{value:.2f}x"


def median_ratio(rows: list[Row]) -> tuple[float | None, bool]:
    """Median of the ratios (a lower bound stands for its bound, which can only raise the
    median), and whether any bound took part; None when no ratio is known."""
    known = [r.ratio for r in rows if r.ratio[0] is not None]
    if not known:
        return None, False
    med, _ = median_or_bound([v for v, _ in known])
    return med, any(b for _, b in known)


def _summary(rows: list[Row], timeout: float) -> list[list]:
    by_n: dict[int, list[Row]] = {}
    for r in rows:
        by_n.setdefault(r.n, []).append(r)
    out = []
    for n, rs in by_n.items():
        t, _ = median_or_bound([r.tgolc.seconds for r in rs])
        p, _ = median_or_bound([r.prolog.seconds for r in rs])
        q, qb = median_ratio(rs)
        same = sum(r.verdict.startswith("same") for r in rs)
        out.append([n, len(rs), seconds(t, timeout), seconds(p, timeout), _ratio(q, qb), f"{same}/{len(rs)}"])
    return out


def report(rows: list[Row], timeout: float, header: str) -> str:
    lines = [header, "", f"Hard timeout {timeout:g} s per process; seconds are whole processes (start-up "
             "included); a ratio with '>' is a lower bound (tgolc killed at the timeout).", ""]
    lines += table(["N", "instances", "tgolc interpret s, median", "swipl s, median",
                    "ratio tgolc / swipl, median", "same first answer"], _summary(rows, timeout))
    lines += ["", "Per instance (benchmarks/generators/coffee.py, variant feasible):", ""]
    detail = [[r.n, r.seed, seconds(r.tgolc.seconds, timeout), seconds(r.prolog.seconds, timeout), _ratio(*r.ratio),
               "" if r.tgolc.steps is None else len(r.tgolc.steps), r.verdict] for r in rows]
    lines += table(["N", "seed", "tgolc s", "swipl s", "ratio", "actions", "first answers"], detail)
    return "\n".join(lines)


def swipl_version() -> str:
    run = run_timed([swipl(), "--version"], 30)
    return run.stdout.strip() or "swipl (version unknown)"


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", type=int, nargs="+", default=[8, 10, 12, 14, 16], help="people per instance")
    p.add_argument("--seeds", type=int, default=3, help="seeds 1..K per size")
    p.add_argument("--timeout", type=float, default=60.0, help="seconds per process (hard)")
    p.add_argument("--out", help="write the Markdown here instead of stdout")
    p.add_argument("--force", action="store_true", help="let --out overwrite an existing file")
    return p


def main(argv: list[str] | None = None) -> int:
    opts = parser().parse_args(argv)
    if swipl() is None:
        print("swipl is not installed (Debian: apt-get install swi-prolog-nox): skipping the SWI-Prolog peer")
        return 0
    rows = []
    with tempfile.TemporaryDirectory(prefix="tgolc-peers-") as tmp:
        for n in opts.sizes:
            for seed in range(1, opts.seeds + 1):
                rows.append(measure(n, seed, Path(tmp), opts.timeout, prolog_first=(seed % 2 == 0)))
                print(f"N={n} seed={seed}: tgolc {seconds(rows[-1].tgolc.seconds, opts.timeout)} s, "
                      f"swipl {seconds(rows[-1].prolog.seconds, opts.timeout)} s, {rows[-1].verdict}", file=sys.stderr)
    header = (f"### Interpreters: tgolc interpret and the SWI-Prolog port\n\n"
              f"Machine: {machine_line()}; {swipl_version()}")
    try:
        write_output(report(rows, opts.timeout, header), opts.out, opts.force)
    except TgolcError as e:
        print(e.render(), file=sys.stderr)
        return e.exit_status
    return 1 if any(r.verdict.startswith(("DIFFERENT", "ERROR")) for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
