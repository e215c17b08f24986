"""How one method's errors are drawn in the line plots (curves.py): styles, points with their interval, legend.

A point is the row's error (relative RMS with both inputs' noise taken out)
with its 95% interval as a bar. Filled: the row is resolved (the interval is
narrow enough to rank the method); hollow: it is not, and the bar says how
far the value may be off. above_noise plays no part.
"""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")  # reports never open a window; must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import markers as mmarkers, ticker  # noqa: E402

from .loader import Row  # noqa: E402

HOLLOW = "white"
CUT = 20.0  # on a log axis a bar's lower end is cut at value / CUT (a bound of 0 would set the axis)
GREY = "#555555"


def method_style(method: str) -> dict:
    palette = {"photon_count": "#7f7f7f", "pathtracer": "#000000", "single": "#1f77b4",
               "direct": "#ff7f0e", "proposed": "#d62728"}
    markers = {"pathtracer": "s", "single": "^", "direct": "v", "proposed": "o"}
    if method in palette:
        return {"color": palette[method], "marker": markers.get(method, "o")}
    extra = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]
    return {"color": extra[sum(map(ord, method)) % len(extra)], "marker": "D"}


def grid(n: int, w: float = 4.4, h: float = 3.4):
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(w * cols + 1.8, h * rows + 0.6), squeeze=False, layout="constrained")
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def log_ticks(ax, axis: str) -> None:
    """Plain-number tick labels on a log axis; 2x and 5x labelled too when it spans under three decades."""
    a = getattr(ax, axis + "axis")
    lo, hi = sorted(ax.get_xlim() if axis == "x" else ax.get_ylim())
    plain = ticker.FuncFormatter(lambda v, _: f"{v:g}")
    a.set_major_formatter(plain)
    if lo > 0 and hi / lo < 1e3:
        a.set_minor_locator(ticker.LogLocator(base=10, subs=(2.0, 5.0)))
        a.set_minor_formatter(plain)
    else:
        a.set_minor_formatter(ticker.NullFormatter())


def plot_y(r: Row, log_y: bool):
    """(y, shape): "point" at the row's error, or "upper" (error 0 on a log axis: drawn at its upper bound,
    the bar reaching down to a caret); None when there is nothing to draw (no error value, or 0 unbounded)."""
    if r.error is None:
        return None
    if r.error > 0 or not log_y:
        return r.error, "point"
    if r.error_hi is not None and r.error_hi > 0:
        return r.error_hi, "upper"
    return None


def draw_points(ax, xs: list, rows: list[Row], style: dict, label: str, log_y: bool = True) -> list[dict]:
    """One method's curve: error against x with its 95% interval as a bar, filled where the row is resolved,
    hollow where it is not. A bar without an upper bound (error_hi null) runs to twice the value and ends in
    an upward caret; on a log axis a lower end under value / CUT is cut there and marked with a caret.

    Artists carry gids "<label> resolved" / "<label> unresolved" (markers), "<label> interval" (bars).
    Returns one record per point drawn: {"row", "x", "y", "lo", "hi", "shape", "filled", "cut", "open"}.
    """
    pts = []
    for x, r in zip(xs, rows):
        p = plot_y(r, log_y)
        if p is not None:
            pts.append({"row": r, "x": x, "y": p[0], "shape": p[1], "filled": r.resolved is True,
                        "lo": r.error_lo, "hi": r.error_hi})
    if not pts:
        return pts
    c = style["color"]
    xs, ys = [p["x"] for p in pts], [p["y"] for p in pts]
    ax.plot(xs, ys, "-", color=c, lw=1.3, label=label, gid="curve")
    lows, highs, up, down = [], [], [], []
    for p in pts:
        y, lo, hi = p["y"], p["lo"], p["hi"]
        if p["shape"] == "upper":  # the interval is [0, hi]
            low, high = 0.0, y
        else:
            low = lo if lo is not None else y
            high = hi if hi is not None else 2 * y
        p["cut"] = log_y and low < y / CUT
        if p["cut"]:
            low = y / CUT
            down.append((p["x"], low))
        p["open"] = hi is None and p["shape"] == "point"
        if p["open"]:
            up.append((p["x"], high))
        lows.append(max(0.0, y - low))
        highs.append(max(0.0, high - y))
    ax.errorbar(xs, ys, yerr=[lows, highs], fmt="none", ecolor=c, elinewidth=0.9, capsize=2, gid=f"{label} interval")
    for pos, marker, tag in ((up, mmarkers.CARETUPBASE, "unbounded"), (down, mmarkers.CARETDOWNBASE, "cut")):
        if pos:
            ax.plot([x for x, _ in pos], [y for _, y in pos], ls="", marker=marker, color=c, ms=5, gid=f"{label} {tag}")
    for filled in (True, False):
        sel = [p for p in pts if p["filled"] is filled]
        if sel:
            ax.plot([p["x"] for p in sel], [p["y"] for p in sel], ls="", marker=style["marker"], color=c, ms=6,
                    mew=1.3, mfc=c if filled else HOLLOW, zorder=3,
                    gid=f"{label} {'resolved' if filled else 'unresolved'}")
    return pts


def legend(fig, axes, pts: list[dict]) -> None:
    """One legend for the whole figure, outside the panels so it never hides a point."""
    seen = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if h.get_gid() == "curve":  # the curve itself has no markers; its entry shows the method's
                st = method_style(lab)
                h = plt.Line2D([], [], color=st["color"], marker=st["marker"], ms=6, lw=1.3)
            seen.setdefault(lab, h)
    handles, labels = list(seen.values()), list(seen)
    extra = []
    if any(p["filled"] for p in pts):
        extra.append(("o", None, "filled: resolved (95%\ninterval narrow enough\nto rank the method)"))
    if any(not p["filled"] for p in pts):
        extra.append(("o", HOLLOW, "hollow: not resolved\n(interval too wide)"))
    if any(p["open"] for p in pts):
        extra.append((mmarkers.CARETUPBASE, None, "caret up: interval\nunbounded above"))
    if any(p["cut"] for p in pts):
        extra.append((mmarkers.CARETDOWNBASE, None, f"caret down: bar cut\nat 1/{CUT:g} of the value"
                      + ("\n(error 0: point at\nits upper bound)" if any(p["shape"] == "upper" for p in pts) else "")))
    for marker, mfc, text in extra:
        handles.append(plt.Line2D([], [], ls="", marker=marker, color=GREY, mew=1.3, **({"mfc": mfc} if mfc else {})))
        labels.append(text)
    fig.legend(handles, labels, fontsize=8, loc="outside right upper")
