"""Subcommands provided by the compiler (registered into the CLI): `tgolc compile`, `tgolc plot`,
`tgolc monitor`, `tgolc example`."""
from __future__ import annotations

import sys


def register(sub) -> None:
    from tgolc.compiler.arguments import gap_fraction, output_args, positive, seconds
    from tgolc.compiler.pipeline import ENCODINGS, TIMES
    from tgolc.compiler.result import OBJECTIVE_WORDS

    objectives = ", ".join(f"{w}{' (default)' if w == 'makespan' else ''}" for w in OBJECTIVE_WORDS)
    objective_help = f"{objectives}, 'minimize EXPR' or 'maximize EXPR'"

    cp = sub.add_parser("compile", help="compile to one MILP, solve it, print an optimal schedule checked by the runtime")
    cp.add_argument("program")
    cp.add_argument("--horizon", type=positive, metavar="ACTIONS",
                    help="most actions in an execution (default: computed, or iterative deepening)")
    cp.add_argument("--objective", help=objective_help)
    from tgolc.compiler.backends.milp.backend import SOLVERS  # a table: no solver, cvxpy or numpy is imported
    cp.add_argument("--solver", default="HIGHS", type=str.upper, choices=list(SOLVERS),
                    help="HIGHS (default, called directly), Z3 (exact: rational numbers, no tolerances; small "
                         "models) or, through cvxpy, SCIP or a GUROBI, CPLEX, MOSEK or COPT installed for it")
    cp.add_argument("--time-limit", type=seconds, metavar="SECONDS", help="seconds for the whole compile and solve (every phase)")
    cp.add_argument("--gap", type=gap_fraction, default=0.0,
                    help="relative MIP gap in [0, 1) at which to stop (default 0: prove optimality)")
    cp.add_argument("--threads", type=positive, help="threads for the solver")
    cp.add_argument("--emit-model", metavar="FILE.lp|FILE.mps|FILE.smt2",
                    help="write the model solved: the MILP as LP or MPS; with --solver Z3 the exact model as SMT-LIB 2")
    cp.add_argument("--encoding", choices=ENCODINGS, default="auto",
                    help="steps: unroll over a horizon (any program); arcs: one selector per edge (programs that "
                         "visit every control state once, such as a tour); auto (default): arcs where they apply")
    cp.add_argument("--no-check", action="store_true", help="skip the trace checker")
    cp.add_argument("--times", choices=TIMES, default="earliest",
                    help="same actions, times chosen earliest (the paper's chooseTimes, default), latest, or robust "
                         "(each window-constrained time near its window's centre)")
    cp.add_argument("--slack", action="store_true",
                    help="each action's earliest and latest time for this action sequence and objective (table and JSON)")
    cp.add_argument("--gantt", metavar="FILE.png|FILE.svg", help="draw the schedule as a Gantt chart")
    cp.add_argument("--explain", action="store_true",
                    help="when there is no execution: the least relaxation of the tests and preconditions that gives "
                         "one, with places, amounts and the schedule then (a short form is shown by default)")
    output_args(cp)
    cp.set_defaults(run=_compile)

    pp = sub.add_parser("plot", help="draw a schedule as a Gantt chart (PNG, SVG or PDF)")
    pp.add_argument("program")
    pp.add_argument("schedule", help="a tgolc-schedule/1 JSON file")
    pp.add_argument("-o", "--output", required=True, metavar="FILE.png|FILE.svg")
    pp.add_argument("--title", help="the chart's title (default: the program and the objective)")
    pp.add_argument("--force", action="store_true", help="let -o overwrite an existing file")
    pp.set_defaults(run=_plot)

    mp = sub.add_parser("monitor", help="execute a schedule: read observed actions from stdin, re-time, re-plan or fail")
    mp.add_argument("program")
    mp.add_argument("schedule", help="a tgolc-schedule/1 JSON file: the schedule to execute")
    mp.add_argument("--times", choices=TIMES, default="earliest", help="how to time the rest (default earliest)")
    mp.add_argument("--objective", help=objective_help)
    mp.add_argument("--time-limit", type=seconds, default=10.0, help="seconds for one re-planning search (default 10)")
    mp.add_argument("--max-extra", type=positive, default=200, help="most actions a re-planned continuation may add (default 200)")
    mp.add_argument("--check-every", action="store_true", help="re-check every new schedule with the checker (default: re-plans only)")
    mp.add_argument("--json", action="store_true", help="one JSON object per observation")
    mp.set_defaults(run=_monitor)

    ep = sub.add_parser("example", help="write a shipped example (and the files it includes) to a directory")
    ep.add_argument("name", nargs="?", help="an example's file name, e.g. coffee.gol (see --list)")
    ep.add_argument("--list", action="store_true", help="list the examples")
    ep.add_argument("-o", "--output-dir", default=".", help="where to write it (default: the current directory)")
    ep.add_argument("--force", action="store_true", help="replace files there that differ")
    ep.set_defaults(run=_example)


def _example(args) -> int:
    from tgolc.examples import command
    return command(args)


def _compile(args) -> int:
    from tgolc.compiler.api import compile_model, load_program
    from tgolc.compiler.arguments import check_output, write_output
    from tgolc.compiler.backends.milp.numbers import check_compilable_numbers, check_objective_numbers
    from tgolc.compiler.deadline import Deadline
    from tgolc.compiler.errors import UsageError
    from tgolc.compiler.output import check_target
    from tgolc.compiler.result import ObjectiveKind

    deadline = Deadline.after(args.time_limit)  # the whole command: reading the program included
    exact = args.solver == "Z3"  # Z3 solves the exact model: written as SMT-LIB 2
    if args.emit_model and not args.emit_model.endswith((".smt2",) if exact else (".lp", ".mps")):
        raise UsageError("--emit-model with --solver Z3 needs a file name ending in .smt2 (the exact model)" if exact
                         else "--emit-model needs a file name ending in .lp or .mps (.smt2 with --solver Z3)")
    if args.emit_model:  # every output refused before any work, not after the solve
        check_target(args.emit_model, args.force, protect=(args.program,), what="model")
    check_output(args, args.program)
    from tgolc.compiler import schedules
    gantt = schedules.image_target(args.gantt, args.force, args.program) if args.gantt else None
    check_objective_numbers(args.objective)  # the option's own text, before it is resolved with the program
    model, goal = load_program(args.program, args.objective)  # parsed once, resolved once
    check_compilable_numbers(model)  # beyond the MILP's floating point: refused here, at the number's place
    r = compile_model(model, path=args.program, horizon=args.horizon, objective=goal, solver=args.solver,
                      gap=args.gap, threads=args.threads, emit_model=args.emit_model, check=not args.no_check,
                      encoding=args.encoding, deadline=deadline, times=args.times, slack=args.slack)
    ranges, notes = r.slack, r.notes
    # horizon_actions: the most actions considered (--horizon's unit; null: every execution); model.steps:
    # the steps the MILP unrolls (a step is a chain of actions, docs/encoding.md)
    doc = {"format": "tgolc-schedule/1", "program": args.program, "status": r.status, "horizon_actions": r.horizon,
           "message": r.message, "model": r.stats}
    if r.schedule is not None:
        doc = r.schedule.to_json() | {"horizon_actions": r.horizon, "message": r.message, "gap": r.gap,
                                      "model": r.stats}
        doc["status"] = r.status
        doc["times"] = args.times
        doc = schedules.schedule_doc(doc, ranges)
    why = _explanation(args, model, goal, r, deadline)
    if why is not None:
        doc["explanation"] = why.to_json()
    human = not args.json
    if human:
        if r.schedule is not None:
            print(schedules.table(r.schedule, ranges))
            for n in notes:
                print(f"note: {n}")
            name, value = r.schedule.objective
            shown = f"{name} = {value}" if r.goal is None or r.goal.kind != ObjectiveKind.NONE else "any execution"
            print(f"{r.status}: {shown}  ({r.message})")
        else:
            print(status_line(r.status, r.message))
        if r.stats:
            print(model_line(r, checking=not args.no_check))
        if why is not None:
            print(why.render(short=not args.explain))
        elif args.explain and r.schedule is not None:
            print("nothing to explain: the program has an execution")
    if r.schedule is not None or args.json:
        write_output(args, [doc], args.program)
    if gantt is not None and r.schedule is not None:
        name, value = r.schedule.objective
        schedules.draw(model, r.schedule, gantt, f"{args.program}: {r.status}, {name} = {value}", args.force)
        print(f"wrote {gantt}", file=sys.stdout if human else sys.stderr)
    return 0 if r.schedule is not None else 1


SHORT_EXPLANATION_SECONDS = 10.0  # the default explanation of "no execution" gives up after this (--explain: none)


def _explanation(args, model, goal, r, deadline):
    """The explanation of no execution (compiler/explain.py): with --explain, or by default (short) when the
    answer is infeasible; None when there is nothing to explain."""
    if r.schedule is not None or not (r.status == "infeasible" or args.explain and r.unproven_infeasible):
        return None  # (before the imports: a compile with a schedule does not load the explainer)
    from tgolc.compiler.api import explain_model
    from tgolc.compiler.deadline import Deadline
    from tgolc.compiler.errors import TimeLimitReached
    from tgolc.compiler.explain import Explanation

    if not args.explain:
        left = deadline.left()
        deadline = Deadline.after(SHORT_EXPLANATION_SECONDS if left is None else max(min(left, SHORT_EXPLANATION_SECONDS), 1e-3))
    horizon = args.horizon or (None if r.provably_bounded else r.horizon)
    try:
        return explain_model(model, horizon=horizon, objective=goal, solver=args.solver, deadline=deadline)
    except TimeLimitReached as e:
        return Explanation("unknown", horizon or 0, message=f"no explanation: {e.message}")


def model_line(r, checking: bool) -> str:
    """`model: 9 steps, 162 variables ...`: the MILP's size in steps (chains of actions), and the
    most actions when a horizon bounded them (the unit of --horizon)."""
    s = r.stats
    shape = "arc encoding" if s.get("encoding") == "arcs" else f"{s['steps']} step{'' if s['steps'] == 1 else 's'}"
    if r.horizon is not None:
        shape += f" (at most {r.horizon} actions)"
    checked = ""
    if r.check is not None and r.check.valid:
        checked = "; checked: valid"
    elif checking and r.schedule is not None:
        checked = "; unchecked"
    if "proof" in s:  # no MILP built: the exact search over the arc model answered (backends/milp/labels.py)
        return f"model: {shape}, no MILP built: {s['proof']} in {r.seconds.get('exact_search', 0):.2f}s" + checked
    return (f"model: {shape}, {s['variables']} variables ({s['binaries']} binary), {s['rows']} rows; "
            f"solved in {r.seconds.get('solve', 0):.2f}s" + checked)


def status_line(status: str, message: str) -> str:
    """`status: message`, the status once: a message that starts with it (`infeasible: the program has no
    execution ...`, `unknown: the time limit ...`) is not prefixed again."""
    first = message.replace(":", " ").split(" ", 1)[0]
    return message if first == status else f"{status}: {message}"


def _plot(args) -> int:
    from tgolc.compiler import schedules
    return schedules.plot(args)


def _monitor(args) -> int:
    from tgolc.compiler import schedules
    return schedules.monitor(args)
