"""Subcommands provided by the compiler (registered into the CLI): `tgolc compile`."""
from __future__ import annotations

import json
import sys


def register(sub, output_args, positive) -> None:
    cp = sub.add_parser("compile", help="compile to one MILP, solve it, print an optimal schedule checked by the runtime")
    cp.add_argument("program")
    cp.add_argument("--horizon", type=positive, help="most actions in an execution (default: computed, or iterative deepening)")
    cp.add_argument("--objective", help="makespan (default), none, actions, 'minimize EXPR' or 'maximize EXPR'")
    cp.add_argument("--solver", default="HIGHS", type=str.upper, choices=["HIGHS", "SCIP"])
    cp.add_argument("--time-limit", type=float, help="seconds for the whole compile and solve")
    cp.add_argument("--gap", type=float, default=0.0, help="relative MIP gap at which to stop (default 0: prove optimality)")
    cp.add_argument("--threads", type=positive)
    cp.add_argument("--emit-model", metavar="FILE.lp|FILE.mps", help="write the MILP (HiGHS only)")
    cp.add_argument("--no-check", action="store_true", help="skip the trace checker")
    output_args(cp)
    cp.set_defaults(run=_compile)


def _compile(args) -> int:
    from compiler.api import compile_file
    from compiler.cli import write_output
    from compiler.errors import UsageError

    if args.emit_model and not args.emit_model.endswith((".lp", ".mps")):
        raise UsageError("--emit-model needs a file name ending in .lp or .mps")
    if args.emit_model and args.solver != "HIGHS":
        raise UsageError("--emit-model is available with --solver HIGHS")
    r = compile_file(args.program, horizon=args.horizon, objective=args.objective, solver=args.solver,
                     time_limit=args.time_limit, gap=args.gap, threads=args.threads, emit_model=args.emit_model,
                     check=not args.no_check)
    doc = {"format": "tgolc-schedule/1", "program": args.program, "status": r.status, "horizon": r.horizon,
           "message": r.message, "model": r.stats}
    if r.schedule is not None:
        doc = r.schedule.to_json() | {"horizon": r.horizon, "message": r.message, "gap": r.gap, "model": r.stats}
        doc["status"] = r.status
    human = not args.json
    if human:
        if r.schedule is not None:
            print(r.schedule.table())
            name, value = r.schedule.objective
            print(f"{r.status}: {name} = {value}  ({r.message})")
        else:
            print(f"{r.status}: {r.message}")
        s = r.stats
        if s:
            print(f"model: horizon {s['horizon']}, {s['variables']} variables ({s['binaries']} binary), {s['rows']} rows; "
                  f"solved in {r.seconds.get('solve', 0):.2f}s" + ("; checked: valid" if r.check is not None and r.check.valid else ""))
    if r.schedule is not None or args.json:
        write_output(args, [doc], args.program)
    return 0 if r.schedule is not None else 1
