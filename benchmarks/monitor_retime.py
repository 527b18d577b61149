"""How fast the execution monitor re-times the rest of a schedule after an observation.

    python -m tgolc.benchmarks.monitor_retime --people 16 --seeds 3 [--delay 1] [--late 0.33] [--compile]

For each seed: a random coffee instance with N people (benchmarks/generators/coffee.py), an initial
schedule (by default the generator's hidden serving order, re-timed exactly by the timeline and
accepted by the checker; with --compile, `compile_file` with a time limit), then one monitor run
over the whole schedule: every `--every`-th action is observed `--delay` later than planned (both
durations, which are deviations, and choices such as a pickup time), the others on time. Reports
the milliseconds of every update that re-timed the rest (median, 90th percentile, max), split by
whether the late action was a deviation, plus the one-off set-up time of the monitor.
"""
from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from fractions import Fraction

from tgolc.benchmarks.generators.coffee import generate, hidden_schedule

TARGET_MS = 50.0


def hidden_steps(n: int, seed: int) -> list[tuple[str, tuple[str, ...]]]:
    """The generator's hidden serving order as an action sequence (its times are re-chosen)."""
    _, plan = hidden_schedule(n, random.Random(seed))
    steps = []
    for i, (p, _, _, _) in enumerate(plan):
        steps += [("pickupCoffee", ()), ("startGo", ("cm", f"office({p})")), ("endGo", ("cm", f"office({p})")),
                  ("giveCoffee", (p,))]
        if i < len(plan) - 1:
            steps += [("startGo", (f"office({p})", "cm")), ("endGo", (f"office({p})", "cm"))]
    return steps


def initial_schedule(model, n: int, seed: int, use_compiler: bool, limit: float):
    from tgolc.compiler.result import Objective
    from tgolc.runtime.checker import check_schedule
    from tgolc.runtime.slack import retimed
    from tgolc.runtime.trace import Schedule, TimedAction

    tried = ""
    if use_compiler:
        from tgolc.compiler.api import compile_model
        t = time.monotonic()
        r = compile_model(model, time_limit=limit)
        if r.schedule is not None:
            return r.schedule, f"compile_file ({r.status}, {time.monotonic() - t:.0f} s)"
        tried = f"compile_file: {r.status} after {time.monotonic() - t:.0f} s; "
    steps = hidden_steps(n, seed)
    draft = Schedule([TimedAction(name, args, Fraction(0)) for name, args in steps], model.path)
    schedule, _ = retimed(model, draft, Objective.makespan(), "earliest")
    verdict = check_schedule(model, schedule)
    if not verdict.valid:
        raise SystemExit(f"the hidden schedule is not an execution: {verdict.render()}")
    return schedule, tried + "hidden order, exact earliest times, checked"


def run(n: int, seed: int, delay: Fraction, late_share: float, use_compiler: bool, limit: float) -> dict:
    from tgolc.compiler.api import load_model_text
    from tgolc.runtime.monitor import Monitor

    model = load_model_text(generate(n, seed), f"coffee_n{n}_s{seed}.gol")
    schedule, source = initial_schedule(model, n, seed, use_compiler, limit)
    t = time.monotonic()
    monitor = Monitor(model, schedule, check="never")
    setup = time.monotonic() - t
    retime = {"deviation": [], "choice": []}
    statuses: dict[str, int] = {}
    draw = random.Random(seed)
    for _ in range(len(schedule.actions)):
        if not monitor.rest:
            break
        nxt = monitor.rest[0]
        late = draw.random() < late_share
        update = monitor.observe(nxt.name, nxt.args, nxt.time + (delay if late else 0))
        statuses[update.status] = statuses.get(update.status, 0) + 1
        if update.status == "retimed":
            retime["deviation" if update.deviation is not None else "choice"].append(update.seconds * 1000)
    return {"seed": seed, "actions": len(schedule.actions), "source": source, "setup_s": setup,
            "statuses": statuses, **retime}


def summary(values: list[float]) -> str:
    if not values:
        return "-"
    q = statistics.quantiles(values, n=10, method="inclusive")[-1] if len(values) >= 2 else values[0]
    return f"{statistics.median(values):.1f} / {q:.1f} / {max(values):.1f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--people", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--delay", type=Fraction, default=Fraction(1), help="how much later the late actions are observed")
    ap.add_argument("--late", type=float, default=1 / 3, help="the share of actions observed late")
    ap.add_argument("--compile", action="store_true", help="start from compile_file's schedule (else the hidden order)")
    ap.add_argument("--compile-limit", type=float, default=120.0)
    a = ap.parse_args(argv)
    rows = [run(a.people, seed, a.delay, a.late, a.compile, a.compile_limit) for seed in range(1, a.seeds + 1)]
    print(f"monitor re-timing, coffee with {a.people} people, {a.late:.0%} of the actions observed {a.delay} late")
    print("| seed | actions | initial schedule | set-up s | updates | re-time ms (median / p90 / max): deviation | choice |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        st = ", ".join(f"{k} {v}" for k, v in sorted(r["statuses"].items()))
        print(f"| {r['seed']} | {r['actions']} | {r['source']} | {r['setup_s']:.2f} | {st} | {summary(r['deviation'])} | {summary(r['choice'])} |")
    every = [x for r in rows for x in r["deviation"] + r["choice"]]
    median = statistics.median(every) if every else float("nan")
    print(f"\nre-timing after an observation: median {median:.1f} ms over {len(every)} re-timings "
          f"(target < {TARGET_MS:.0f} ms: {'met' if median < TARGET_MS else 'NOT met'})")
    return 0 if median < TARGET_MS else 1


if __name__ == "__main__":
    sys.exit(main())
