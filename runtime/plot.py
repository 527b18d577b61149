"""Draw a Gantt chart (runtime/gantt.py) with matplotlib, to PNG, SVG or PDF.

matplotlib is imported only here; figures are made with `matplotlib.figure.Figure`, without pyplot,
so no display is needed and a notebook's own backend is left alone. Layout: actions as
labelled markers on a time axis at the top (actions at the same time share one label); below it
one row per fluent whose value changes: processes as bars, functional fluents as labelled
segments, and the program's time windows as shaded bands on the rows they concern.
"""
from __future__ import annotations

from collections import defaultdict
from fractions import Fraction
from pathlib import Path

from tgolc.compiler.errors import UsageError
from tgolc.runtime.gantt import Chart
from tgolc.runtime.trace import fmt_time

FORMATS = (".png", ".svg", ".pdf")
PROCESS = "#4c72b0"
VALUE = ("#dbe5f1", "#f2dcdb", "#ebf1de", "#e4dfec", "#fde9d9", "#daeef3")
WINDOW = "#f0a202"


def check_format(path: str | Path) -> Path:
    """The path, if its ending names a format this module draws (its writability is
    compiler/output.py's concern)."""
    target = Path(path)
    if target.suffix.lower() not in FORMATS:
        raise UsageError(f"cannot tell the image format of {target}", hint="name the file .png, .svg or .pdf")
    return target


def render(c: Chart, path: str | Path) -> Path:
    target = check_format(path)
    figure(c).savefig(target, dpi=110)
    return target


def svg(c: Chart) -> str:
    """The chart as SVG text, its labels kept as text (searchable, smaller): for notebooks."""
    import io

    import matplotlib

    buf = io.StringIO()
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        figure(c).savefig(buf, format="svg")
    return buf.getvalue()


def figure(c: Chart):
    """The matplotlib figure of the chart (not shown, not saved)."""
    from matplotlib.figure import Figure

    lo, hi = _extent(c)
    groups = _marker_groups(c)
    top = 0.55 + 0.062 * max(len(t) for ts in groups.values() for t in ts) if groups else 1.0
    fig = Figure(figsize=(max(10, 0.5 * len(groups) + 4), top + 0.38 * len(c.rows) + 1.2))
    ax_act, ax = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [top, 0.38 * max(len(c.rows), 1)]})
    _draw_actions(ax_act, groups)
    ax.set_xlim(lo, hi)
    _draw_rows(ax, c, lo, hi)
    ax.set_xlabel("time")
    ax_act.set_title(c.title, fontsize=10, loc="left")
    fig.tight_layout()
    return fig


def _extent(c: Chart) -> tuple[float, float]:
    """From just before the first action or window (an idle start is cut, its bars run in from
    the left edge) to just after the last."""
    first = [m.time for m in c.markers] or [c.start]
    points = [min(first), c.end] + [b.lo for b in c.bands if b.lo is not None] + [b.hi for b in c.bands if b.hi is not None]
    lo, hi = float(min(points)), float(max(points))
    pad = max(1.0, (hi - lo) * 0.04)
    return max(float(c.start), lo - pad) if c.start <= min(first) else lo - pad, hi + pad


def _marker_groups(c: Chart) -> dict[Fraction, list[str]]:
    groups: dict[Fraction, list[str]] = defaultdict(list)
    for m in c.markers:
        groups[m.time].append(m.text)
    return dict(groups)


def _draw_actions(ax, groups: dict) -> None:
    for t, texts in groups.items():
        ax.plot([float(t)], [0], marker="v", color="black", markersize=5, clip_on=False)
        ax.annotate(fmt_time(t), (float(t), 0), xytext=(0, 5), textcoords="offset points", va="bottom", ha="center", fontsize=6)
        ax.annotate("\n".join(texts), (float(t), 0), xytext=(0, 14), textcoords="offset points", rotation=90,
                    va="bottom", ha="center", fontsize=7, linespacing=1.1)
    ax.set_ylim(0, 1)
    ax.set_yticks([])
    for side in ("left", "right", "top"):
        ax.spines[side].set_visible(False)
    ax.tick_params(axis="x", labelbottom=False)
    ax.set_ylabel("actions", rotation=0, ha="right", va="bottom", fontsize=8)


def _draw_rows(ax, c: Chart, lo: float, hi: float) -> None:
    n = len(c.rows)
    for band in c.bands:
        y = n - 1 - band.row
        start = float(band.lo) if band.lo is not None else lo
        end = float(band.hi) if band.hi is not None else hi
        ax.add_patch(_rect((start, y - 0.42), end - start, 0.84, WINDOW, 0.25, edge=WINDOW))
        ax.text(start + 0.3, y + 0.3, band.text, fontsize=6, ha="left", va="center", color="#7a4f00", clip_on=True)
    for i, row in enumerate(c.rows):
        y = n - 1 - i
        for j, bar in enumerate(row.bars):
            _draw_bar(ax, row, bar, y, j, hi)
    ax.set_yticks(range(n))
    ax.set_yticklabels([r.label for r in reversed(c.rows)], fontsize=8)
    ax.set_ylim(-0.6, n - 0.4)
    ax.grid(axis="x", color="#dddddd", linewidth=0.6)
    ax.set_axisbelow(True)


def _draw_bar(ax, row, bar, y: float, j: int, hi: float) -> None:
    start = float(bar.start)
    end = hi if bar.open_end else float(bar.end)
    width = max(end - start, (hi - start) * 0.002, 0.15)
    if row.kind == "process":
        ax.add_patch(_rect((start, y - 0.3), width, 0.44, PROCESS, 0.9 if not bar.open_end else 0.55, edge="white"))
    else:
        ax.add_patch(_rect((start, y - 0.3), width, 0.6, VALUE[j % len(VALUE)], 1.0, edge="#777777"))
        if bar.text:
            ax.text(max(start, ax.get_xlim()[0]) + 0.4, y, bar.text, fontsize=6.5, ha="left", va="center", clip_on=True)


def _rect(xy, w, h, color, alpha, hatch=None, edge=None):
    from matplotlib.patches import Rectangle
    return Rectangle(xy, w, h, facecolor=color, alpha=alpha, hatch=hatch, edgecolor=edge or "none", linewidth=0.6)
