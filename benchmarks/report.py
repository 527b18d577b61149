"""What a run means: verdicts against best_known.csv, compiled/hand-written ratios, the CSV/JSON
files, the Markdown summary and the PNG plots.

Every file of a run is written by `write_file` (atomically: a temporary file in the same
directory, then renamed), called from `write_results` and the plots only."""
from __future__ import annotations

import csv
import io
import json
import statistics
from fractions import Fraction
from pathlib import Path

from tgolc.compiler.output import atomic_path, write_text

# ---------------------------------------------------------------------------------------------
# verdicts


def tolerance(value: str) -> Fraction:
    """Half a unit in the last decimal place the best-known value is written with (0 for integers)."""
    decimals = len(value.split(".", 1)[1]) if "." in value else 0
    return Fraction(1, 2 * 10 ** decimals) if decimals else Fraction(0)


def verdict(status: str, value: str | None, known: str | None, proven: bool | None) -> str:
    """Compare a result with the best-known value of the same objective.

    An `optimal` result must equal a proven optimum; it may never be worse than any best-known
    value (that value is a feasible tour's); a feasible result may never beat a proven optimum."""
    if known is None:
        return "no best-known value"
    if value is None:
        return "no result"
    diff = Fraction(value) - Fraction(known)
    tol = tolerance(known)
    if status == "optimal":
        if abs(diff) <= tol:
            return "match"
        if diff > tol:
            return "BUG: optimal but worse than best known"
        return "BUG: below the proven optimum" if proven else "improves the best known (unproven) value"
    if diff < -tol and proven:
        return "BUG: below the proven optimum"
    return "equals best known (not proven)" if abs(diff) <= tol else "worse than best known"


def _ratio(a, b) -> float | None:
    return a / b if a is not None and b else None


def annotate(by_suite: dict[str, list[dict]]) -> None:
    """Add verdicts to tsptw/reference rows and, when both ran, the compiled/hand-written ratios."""
    for suite in ("tsptw", "reference"):
        for r in by_suite.get(suite, []):
            r["verdict"] = verdict(r.get("status", ""), _value(r), r.get("best_known"), r.get("proven"))
    ref = {(r["set"], r["instance"], r["objective_kind"]): r for r in by_suite.get("reference", [])}
    for r in by_suite.get("tsptw", []):
        h = ref.get((r["set"], r["instance"], r["objective_kind"]))
        if h is None:
            continue
        r["ref_status"], r["ref_value"] = h.get("status"), _value(h)
        r["ref_solve_s"], r["ref_total_s"] = h.get("solve_s"), h.get("total_s")
        r["ref_variables"], r["ref_rows"] = h.get("variables"), h.get("rows")
        both = r.get("status") == "optimal" and h.get("status") == "optimal"
        r["ratio_solve"] = _ratio(r.get("solve_s"), h.get("solve_s")) if both else None
        r["ratio_total"] = _ratio(r.get("total_s"), h.get("total_s")) if both else None
        if both and Fraction(r["objective"]) != Fraction(h["objective"]):
            r["verdict"] = f"BUG: optimal {r['objective']} but the hand-written MILP proves {h['objective']}"


def _value(r: dict) -> str | None:
    """The objective found, as an exact rational string (None when there is no schedule)."""
    return r.get("objective")


FAILED = ("error", "not run")  # statuses of a task that did not measure anything


def failures(by_suite) -> list[dict]:
    """The tasks that failed: an error in the program, tgolc or the worker, or not run at all."""
    return [r for rows in by_suite.values() for r in rows if r.get("status") in FAILED]


def bugs(by_suite) -> list[dict]:
    out = [r for s in ("tsptw", "reference") for r in by_suite.get(s, []) if str(r.get("verdict", "")).startswith("BUG")]
    out += [r for r in by_suite.get("paper", []) + by_suite.get("tsptw", []) if r.get("valid") is False]
    out += [r for r in by_suite.get("coffee-scaling", []) if r.get("ok") == "NO" and r.get("status") not in ("timeout",)]
    return out


# ---------------------------------------------------------------------------------------------
# files


PLOTS = {"tsptw": ("tsptw_time.png", "tsptw_model_size.png", "tsptw_objective.png"),
         "reference": ("tsptw_time.png", "tsptw_model_size.png", "tsptw_objective.png"),
         "coffee-scaling": ("coffee_scaling.png",)}


def result_files(out: Path, suites: list[str]) -> list[Path]:
    """Every file a run of these suites may write into `out`."""
    names = ["summary.md"] + [f"{s}.{ext}" for s in suites for ext in ("csv", "json")]
    names += [n for s in suites for n in PLOTS.get(s, ()) if n not in names]
    return [out / n for n in dict.fromkeys(names)]


def write_file(path: Path, data: str | bytes) -> Path:
    """Write `data` to `path` atomically (never a half-written result file): compiler/output.py."""
    if isinstance(data, str):
        return write_text(path, data, force=True)
    with atomic_path(path, force=True, may_be_empty=True) as tmp:
        tmp.write_bytes(data)
    return path


def rows_csv(rows: list[dict]) -> str:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys and k not in ("actions", "tour")]
    fh = io.StringIO(newline="")
    w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    return fh.getvalue()


def write_results(out: Path, by_suite: dict[str, list[dict]], meta: dict, opts,
                  with_plots: bool = True) -> tuple[str, list[Path]]:
    """All files of a run: <suite>.csv and .json, the plots, summary.md. Returns the summary and the files."""
    written = []
    for suite, rows in by_suite.items():
        written.append(write_file(out / f"{suite}.csv", rows_csv(rows)))
        doc = {"suite": suite, "machine": meta, "rows": rows}
        written.append(write_file(out / f"{suite}.json", json.dumps(doc, indent=1, default=str)))
    images = plots(out, by_suite) if with_plots else []
    text = summary(by_suite, meta, images, opts)
    written.append(write_file(out / "summary.md", text))
    return text, written + images


# ---------------------------------------------------------------------------------------------
# Markdown


def _f(x, nd=2) -> str:
    return "" if x is None else f"{x:.{nd}f}"


def _short(v: str | None, nd: int = 4) -> str:
    if v is None:
        return ""
    f = Fraction(v)
    return str(f.numerator) if f.denominator == 1 else f"{float(f):.{nd}f}"


def _table(header: list[str], lines: list[list]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join("" if c is None else str(c) for c in line) + " |" for line in lines]
    return out


def _sizes(r) -> tuple:
    """The (variables, rows) cells of a compile's row: the MILP's, or for an answer the exact search gave
    with no MILP built (compiler/backends/milp/labels.py) `no MILP` and its labels."""
    if r.get("variables") is None and r.get("labels") is not None:
        return f"no MILP ({r['labels']} labels)", ""
    return r.get("variables"), r.get("rows")


def _med(xs) -> float | None:
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def paper_md(rows) -> list[str]:
    lines = []
    for r in rows:
        if r["kind"] == "interpret":
            what = (f"{r.get('executions')} execution(s)" + (", exhaustive" if r.get("exhausted") else "")
                    if r.get("all") else "first execution")
            value = r.get("first_makespan") if not r.get("all") else f"first {r.get('first_makespan')}, best {r.get('best_makespan')}"
            lines.append([r["program"], r["tool"], r.get("status"), what, value, _f(r.get("total_s")), ""])
        else:
            lines.append([r["program"], r["tool"], r.get("status"), f"horizon {r.get('horizon')}", _short(r.get("objective")),
                          _f(r.get("total_s")), _model(r)])
    return _table(["program", "tool", "status", "what", "makespan", "seconds", "model"], lines)


def _model(r) -> str:
    variables, rows = _sizes(r)
    size = variables if r.get("variables") is None else f"{variables} vars, {rows} rows"
    return f"{size}, valid={r.get('valid')}"


def coffee_md(rows, limit: float) -> list[str]:
    lines = []
    for n in sorted({r["n"] for r in rows}):
        for v in ("feasible", "unreachable", "clash"):
            rs = [r for r in rows if r["n"] == n and r["variant"] == v]
            if not rs:
                continue
            st = ", ".join(f"{s} {sum(1 for r in rs if r.get('status') == s)}" for s in sorted({r.get("status") for r in rs}))
            ratios = [float(r["ratio"].lstrip(">")) for r in rs if r.get("ratio") and not r["ratio"].startswith(">")]
            interp = [r.get("interp first s") if r.get("interp first s") is not None else limit for r in rs]
            lines.append([n, v, len(rs), st, _f(_med(r.get("total s") for r in rs)), _f(_med(interp)),
                          _f(_med(ratios)), _med(r.get("variables") for r in rs), _med(r.get("rows") for r in rs),
                          sum(1 for r in rs if r.get("ok") == "yes")])
    return _table(["N", "variant", "runs", "compiler statuses", "compile total s (median)",
                   f"interp first s (median, >{limit:g} counted as {limit:g})", "ratio interp/compiler (median)",
                   "variables (median)", "rows (median)", "as expected"], lines)


def tsptw_md(rows) -> list[str]:
    lines = []
    for r in rows:
        known = "" if r.get("best_known") is None else f"{r['best_known']}{'' if r.get('proven') else ' (unproven)'}"
        lines.append([f"{r['set']}/{r['instance']}", r["customers"], r["objective_kind"], r.get("status"),
                      _short(r.get("objective")), known, r.get("verdict"), *_sizes(r),
                      _f(r.get("solve_s")), _f(r.get("total_s") or r.get("wall_s")), r.get("ref_status", ""),
                      _short(r.get("ref_value")), _f(r.get("ref_solve_s")), _f(r.get("ratio_solve")),
                      _f(r.get("ratio_total"))])
    return _table(["instance", "n", "objective", "tgolc status", "tgolc value", "best known", "verdict", "variables",
                   "rows", "solve s", "total s", "hand-written status", "hand-written value", "hand-written solve s",
                   "ratio solve", "ratio total"], lines)


def reference_md(rows) -> list[str]:
    lines = [[f"{r['set']}/{r['instance']}", r["customers"], r["objective_kind"], r.get("status"), _short(r.get("objective")),
              r.get("best_known"), r.get("verdict"), r.get("variables"), r.get("rows"), _f(r.get("solve_s"))] for r in rows]
    return _table(["instance", "n", "objective", "status", "value", "best known", "verdict", "variables", "rows",
                   "solve s"], lines)


def targets_md(by_suite, limit: float) -> list[str]:
    out = []
    ts = by_suite.get("tsptw", [])
    n20 = [r for r in ts if r["set"] == "dumas" and r["customers"] == 20]
    if n20:
        ok = [r for r in n20 if r.get("status") == "optimal" and (r.get("total_s") or 1e9) <= 60]
        worst = max((r.get("total_s") or r.get("wall_s") or 0) for r in n20)
        out.append(f"* Every Dumas n20 instance optimal within 60 s: {len(ok)}/{len(n20)} runs "
                   f"({'met' if len(ok) == len(n20) else 'missed'}; slowest {worst:.1f} s, limit {limit:g} s).")
    ratios = [r["ratio_solve"] for r in ts if r["set"] == "dumas" and r["customers"] in (20, 40)
              and r.get("ratio_solve") is not None]
    pairs = [r for r in ts if r["set"] == "dumas" and r["customers"] in (20, 40) and "ref_status" in r]
    if pairs:
        unsolved = sum(1 for r in pairs if r.get("ratio_solve") is None)
        med = _med(ratios)
        out.append("* Compiled within 3x of the hand-written MILP (median solve-time ratio, Dumas n20/n40): "
                   + (f"median {med:.1f}x over {len(ratios)} pairs both optimal" if med is not None else "no pair both optimal")
                   + (f"; {unsolved} of {len(pairs)} pairs not counted because tgolc did not reach optimality "
                      f"within {limit:g} s (the ratio there is > {limit:g} / hand-written time)" if unsolved else "")
                   + (" (met)." if med is not None and med <= 3 and not unsolved else " (missed)."))
    co = [r for r in by_suite.get("coffee-scaling", []) if r["n"] == 40 and r["variant"] == "feasible"]
    if co:
        ok = [r for r in co if r.get("status") in ("optimal",) and (r.get("total s") or 1e9) <= 60]
        out.append(f"* Coffee N = 40 within 60 s: {len(ok)}/{len(co)} feasible-variant runs optimal within 60 s.")
    return out


def summary(by_suite, meta, plots, opts) -> str:
    m = meta
    out = ["# Benchmark results", "",
           f"Run {m['date']} on {m['host']}: {m['processor']}, {m['cpus']} CPUs (shared, noisy), {m['platform']}, "
           f"Python {m['python']}, " + ", ".join(f"{k} {v}" for k, v in m["versions"].items()) +
           (f"; tgolc commit {m['git_commit']}" if m.get("git_commit") else f"; tgolc {m.get('tgolc', '')} (installed, not a git checkout)") + (f" plus uncommitted compiler/runtime changes (diff {m['compiler_runtime_uncommitted_diff']})"
                                                  if m["compiler_runtime_uncommitted_diff"] else "") +
           f". Time limit {opts.time_limit:g} s per instance, "
           + (f"on the Dask cluster of {opts.scheduler}." if getattr(opts, "scheduler", None)
              else f"{getattr(opts, 'workers', None) or 1} worker(s)."), ""]
    t = targets_md(by_suite, opts.time_limit)
    if t:
        out += ["## Targets", ""] + t + [""]
    b = bugs(by_suite)
    out += ["## Bugs found by this run", ""]
    out += [f"* {r['id']}: {r.get('verdict') or r.get('message') or r.get('status')}" for r in b] or ["* none"]
    out.append("")
    failed = failures(by_suite)
    if failed:
        out += [f"## Tasks that failed ({len(failed)} of {sum(map(len, by_suite.values()))}: nothing measured)", ""]
        out += [f"* {r['id']}: {r.get('status')}: {r.get('message') or ''}" for r in failed] + [""]
    sections = {"paper": ("Paper programs", paper_md), "coffee-scaling": ("Coffee scaling", None),
                "tsptw": ("TSPTW: compiled program vs best known (and vs the hand-written MILP)", tsptw_md),
                "reference": ("TSPTW: the hand-written MILP", reference_md)}
    for s, rows in by_suite.items():
        title, fn = sections[s]
        if s == "reference" and "tsptw" in by_suite:
            continue  # merged into the tsptw table
        out += [f"## {title}", ""]
        out += coffee_md(rows, opts.time_limit) if s == "coffee-scaling" else fn(rows)
        out.append("")
    if plots:
        out += ["## Plots", ""] + [f"![{p.stem}]({p.name})" for p in plots] + [""]
    return "\n".join(out)


# ---------------------------------------------------------------------------------------------
# plots


def plots(out: Path, by_suite) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    made = []
    ts, ref = by_suite.get("tsptw", []), by_suite.get("reference", [])
    if ts or ref:
        made += [_plot_times(out, ts, ref), _plot_sizes(out, ts, ref)]
        if any(r.get("objective") and r.get("best_known") for r in ts + ref):
            made.append(_plot_objective(out, ts, ref))
    co = by_suite.get("coffee-scaling", [])
    if co:
        made.append(_plot_coffee(out, co))
    return made


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return write_file(path, buf.getvalue())


def _jitter(n: int, i: int) -> float:
    return n + (i - 1.5) * 0.3


def _plot_times(out, ts, ref) -> Path:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    series = [("tgolc makespan", ts, "makespan", "o"), ("tgolc travel time", ts, "travel_time", "s"),
              ("hand-written makespan", ref, "makespan", "^"), ("hand-written travel time", ref, "travel_time", "v")]
    for i, (label, rows, kind, marker) in enumerate(series):
        rs = [r for r in rows if r["objective_kind"] == kind]
        color = f"C{i}"
        solved = [r for r in rs if r.get("status") == "optimal"]
        other = [r for r in rs if r.get("status") != "optimal"]
        if solved:
            ax.scatter([_jitter(r["customers"], i) for r in solved], [max(r.get("solve_s") or 0, 1e-2) for r in solved],
                       marker=marker, color=color, label=label, alpha=0.75)
        if other:
            ax.scatter([_jitter(r["customers"], i) for r in other],
                       [max(r.get("solve_s") or r.get("wall_s") or r["time_limit"], 1e-2) for r in other],
                       marker=marker, facecolors="none", edgecolors=color, alpha=0.9,
                       label=f"{label}: not optimal (limit)")
    ax.set_yscale("log")
    ax.set_xlabel("customers")
    ax.set_ylabel("solve seconds (cvxpy + HiGHS)")
    ax.set_title("TSPTW: solve time (hollow: stopped by the time limit)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, out / "tsptw_time.png")


def _plot_sizes(out, ts, ref) -> Path:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for rows, name, marker in ((ts, "tgolc", "o"), (ref, "hand-written", "^")):
        rs = [r for r in rows if r.get("variables") and r["objective_kind"] == (rows[0]["objective_kind"] if rows else "")]
        if not rs:
            continue
        ax.scatter([r["customers"] for r in rs], [r["variables"] for r in rs], marker=marker, label=f"{name} variables")
        ax.scatter([r["customers"] for r in rs], [r["rows"] for r in rs], marker=marker, facecolors="none",
                   edgecolors="k", label=f"{name} rows")
    ax.set_yscale("log")
    ax.set_xlabel("customers")
    ax.set_ylabel("count")
    ax.set_title("TSPTW: model size")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, out / "tsptw_model_size.png")


def _plot_objective(out, ts, ref) -> Path:
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 5))
    allv = []
    for rows, name, marker in ((ts, "tgolc", "o"), (ref, "hand-written", "^")):
        for st, fill in (("optimal", True), ("feasible", False)):
            rs = [r for r in rows if r.get("status") == st and r.get("objective") and r.get("best_known")]
            if not rs:
                continue
            xs = [float(Fraction(r["best_known"])) for r in rs]
            ys = [float(Fraction(r["objective"])) for r in rs]
            allv += xs + ys
            kw = {} if fill else {"facecolors": "none", "edgecolors": "C3"}
            ax.scatter(xs, ys, marker=marker, label=f"{name} {st}", alpha=0.75, **kw)
    if allv:
        lo, hi = min(allv), max(allv)
        ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="= best known")
    ax.set_xlabel("best known (same objective)")
    ax.set_ylabel("objective found")
    ax.set_title("TSPTW: objective vs best known")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, out / "tsptw_objective.png")


def _plot_coffee(out, rows) -> Path:
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for v, marker in (("feasible", "o"), ("unreachable", "s"), ("clash", "^")):
        rs = [r for r in rows if r["variant"] == v]
        if not rs:
            continue
        a1.scatter([r["n"] for r in rs], [max(r.get("total s") or r.get("compile wall s") or r["time_limit"], 1e-2) for r in rs],
                   marker=marker, label=f"compiler, {v}")
        a1.scatter([r["n"] + 0.4 for r in rs], [max(r.get("interp first s") or r["time_limit"], 1e-2) for r in rs],
                   marker=marker, facecolors="none", edgecolors="k", label=f"interpreter, {v}")
        a2.scatter([r["n"] for r in rs if r.get("variables")], [r["variables"] for r in rs if r.get("variables")],
                   marker=marker, label=f"variables, {v}")
    a1.set_yscale("log")
    a1.set_xlabel("N (people)")
    a1.set_ylabel("seconds (timeouts at the limit)")
    a1.set_title("coffee: time")
    a1.legend(fontsize=7)
    a2.set_yscale("log")
    a2.set_xlabel("N (people)")
    a2.set_title("coffee: model size")
    a2.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, out / "coffee_scaling.png")
