"""The `tgolc` command line: interpret, check, compile."""
from __future__ import annotations

import argparse
import errno
import gc
import os
import sys

from tgolc.compiler.arguments import check_output, output_args, positive, seconds, write_output
from tgolc.compiler.errors import TgolcError


def run() -> None:
    """The process's entry point (`tgolc`, `python -m tgolc`): main(), then exit with its status. The
    collector keeps the thresholds a command runs with (pipeline.COLLECTOR_THRESHOLDS) to the end, and
    the heap is frozen (gc.freeze) before the exit: put back at the end of main, the defaults made the
    next allocation collect the young objects the command left (0.1 s after a TSPTW compile with 40
    customers), and the interpreter's shut-down collections would walk the whole heap once more (0.06 s)
    just before the process gives it all back. Exit handlers and the closing of files run as always."""
    from tgolc.compiler.pipeline import COLLECTOR_THRESHOLDS
    gc.set_threshold(*COLLECTOR_THRESHOLDS)  # main's few_collections then has nothing to raise or put back
    status = main()
    gc.freeze()
    sys.exit(status)


def main(argv: list[str] | None = None) -> int:
    from tgolc.compiler.pipeline import few_collections
    with few_collections():  # every command, as a compile through the API: the caller's collector as it was after
        return _main(sys.argv[1:] if argv is None else argv)


def _main(argv: list[str]) -> int:
    try:
        if argv[:1] == ["bench"]:  # its own options and processes (benchmarks/run.py), parsed there
            from tgolc.benchmarks.cli import main as bench
            return bench(argv[1:])
        args = _parser().parse_args(argv)
        from tgolc.compiler.deep_stack import on_deep_stack
        return on_deep_stack(args.run, args)  # programs nested up to MAX_NESTING deep
    except TgolcError as e:
        print(e.render(), file=sys.stderr)
        return e.exit_status
    except KeyboardInterrupt:
        print("tgolc: interrupted", file=sys.stderr)
        return 130
    except MemoryError:  # a resource limit, not a bug: say so in one line
        print("tgolc: out of memory: the program (or its grounding, or its MILP) is too large for the memory "
              "this process may use\n    hint: a smaller instance, a smaller --horizon, or more memory", file=sys.stderr)
        return 1
    except BrokenPipeError:  # `tgolc ... | head`: the reader has gone, nothing more to say
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
    except OSError as e:
        if e.errno not in RESOURCE_ERRNOS:
            return _internal(e)
        print(f"tgolc: out of resources: {e.strerror}", file=sys.stderr)
        return 1
    except Exception as e:  # a bug in tgolc, not bad input
        return _internal(e)


RESOURCE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.ENOMEM, errno.EFBIG, errno.EMFILE, errno.ENFILE}


def _internal(e: Exception) -> int:
    if os.environ.get("TGOLC_DEBUG"):
        raise e
    print(f"tgolc: internal error: {type(e).__name__}: {e}\n    (set TGOLC_DEBUG=1 for a traceback and report it)",
          file=sys.stderr)
    return 1


def _parser() -> argparse.ArgumentParser:
    from tgolc import __version__

    p = argparse.ArgumentParser(prog="tgolc", description="Temporal GOLOG programs: interpret, check, compile to MILP.")
    p.add_argument("--version", action="version", version=f"tgolc {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    ip = sub.add_parser("interpret", help="run the reference interpreter (the paper's depth-first search)")
    ip.add_argument("program")
    ip.add_argument("--all", action="store_true", help="enumerate every execution")
    ip.add_argument("--max-steps", type=positive, default=10_000, help="most actions in one execution (default 10000)")
    ip.add_argument("--max-unfold", type=positive, default=2_000,
                    help="most procedure calls and loop iterations between two actions (default 2000)")
    ip.add_argument("--time-limit", type=seconds, default=None, help="seconds before the search gives up")
    ip.add_argument("--objective", help="what to report of each execution: makespan (default, unless the program "
                                        "declares one), none, actions, 'minimize EXPR' or 'maximize EXPR'")
    output_args(ip)
    ip.set_defaults(run=_interpret)

    cp = sub.add_parser("check", help="check that a schedule is an execution of the program")
    cp.add_argument("program")
    cp.add_argument("schedule", help="a tgolc-schedule/1 JSON file")
    cp.set_defaults(run=_check)

    from tgolc.compiler import commands  # the compiler's subcommands live beside the compiler
    commands.register(sub)
    from tgolc.benchmarks.cli import add_parser as add_bench  # `tgolc bench`: the batch benchmark runner
    add_bench(sub)
    return p


def _interpret(args) -> int:
    from tgolc.compiler.api import load_program
    from tgolc.runtime.interpreter import interpret
    from tgolc.runtime.semantics import Limits

    check_output(args, args.program)
    model, goal = load_program(args.program, args.objective)
    result = interpret(model, all=args.all, limits=Limits(args.max_steps, args.max_unfold), time_limit=args.time_limit,
                       objective=goal)
    docs = [_interpreted_json(e) for e in result.executions]
    human = not args.json
    show_objective = args.all or args.objective is not None or model.objective is not None
    for i, ex in enumerate(result.executions, 1):
        if human:
            if args.all:
                print(f"execution {i}:")
            print(ex.schedule.table())
            if show_objective and goal.valued:
                print(_objective_line(ex, goal.sense))
            for n in ex.notes:
                print(f"note: {n}")
    if docs:
        write_output(args, docs, args.program)
    elif args.json:  # no schedule: a status document (no "actions", so that `check` cannot take it for one)
        write_output(args, [{"format": "tgolc-schedule/1", "program": args.program, "status": result.status,
                             "deepest": result.deepest_json()}], args.program)
    out = sys.stdout if human else sys.stderr
    status_out = out
    if result.timed_out:
        print(f"tgolc: the time limit of {args.time_limit}s ran out after {len(docs)} execution(s); there may be more",
              file=sys.stderr)
        status_out = sys.stderr
    elif result.cut:
        print(f"tgolc: the search was cut by its bounds (--max-steps {args.max_steps}, --max-unfold {args.max_unfold}); "
              + ("there may be more executions" if docs else "no execution was found within them"), file=sys.stderr)
        status_out = sys.stderr
    if not docs:
        if result.status == "no-execution":
            print("no execution: the program cannot be executed from the initial situation", file=out)
        explanation = result.explanation()  # where the search got furthest, and what failed there
        if explanation is not None:
            print(explanation, file=status_out)
        return 1
    if args.all and human:
        best = result.best()
        complete = result.exhausted and not result.cut
        if best is not None:
            i, opt = best
            print(f"best{'' if complete else ' of these'}: {goal.name} = {_optimum_text(opt, goal.sense)} (execution {i})",
                  file=out if complete else status_out)
        if complete:
            more = f" ({result.derivations} derivations)" if result.derivations != len(docs) else ""
            print(f"{len(docs)} execution(s){more}", file=out)
    return 0


def _objective_line(ex, sense: str) -> str:
    """`makespan = 165`, and what the action sequence allows at best when chooseTimes' times do not reach it."""
    from tgolc.runtime.trace import fmt_time
    name, value = ex.schedule.objective
    text = f"{name} = {fmt_time(value) if value is not None else 'not fixed by these times'}"
    if ex.best is not None and not (ex.best.attained and ex.best.bound == value):
        text += f" at these times; at best {_optimum_text(ex.best, sense)} for these actions"
    return text


def _optimum_text(opt, sense: str) -> str:
    from tgolc.runtime.trace import fmt_time
    if opt.bound is None:
        return "unbounded" if not opt.attained else "none"
    bound = "an infimum" if sense == "min" else "a supremum"
    return fmt_time(opt.bound) if opt.attained else f"{fmt_time(opt.bound)} ({bound}, not attained)"


def _interpreted_json(ex) -> dict:
    """An execution's schedule document; with --all also the objective's optimum for its actions."""
    from dataclasses import replace

    from tgolc.runtime.trace import fmt_time
    if ex.best is None:
        return ex.schedule.to_json()
    bound = fmt_time(ex.best.bound) if ex.best.bound is not None else None
    optimum = {"value": bound, "attained": ex.best.attained}
    return replace(ex.schedule, extra={**ex.schedule.extra, "optimum": optimum}).to_json()


def _check(args) -> int:
    from tgolc.compiler.api import load_model
    from tgolc.runtime.checker import check_schedule
    from tgolc.runtime.trace import load_schedule

    model = load_model(args.program)
    schedule = load_schedule(args.schedule)
    result = check_schedule(model, schedule)
    print(result.render())
    return 0 if result.valid else 1


if __name__ == "__main__":
    run()
