"""Line plots: error against run time, and error against each swept parameter.

Both draw one curve per method of the rows' `error` (relative RMS with both
inputs' noise taken out) with its 95% interval (points.py: filled where
resolved, hollow where the interval is too wide to rank the method), and the
reference's noise floor as a dashed grey line for scale: the noise an error
measurement against this reference has to see through.
"""
from __future__ import annotations

import textwrap
import matplotlib

matplotlib.use("Agg")  # reports never open a window; must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import labels as budget_labels  # noqa: E402
from .loader import (KIND_NAME, Row, best_budget_rows, fmt_value as _fmt, is_num as _is_num,  # noqa: E402
                     method_sort_key)
from .points import draw_points, grid, legend, log_ticks, method_style  # noqa: E402

MAX_PANELS = 9
Y_LABEL = "error, noise taken out\n(relative RMS, 95% interval)"


def _noise_lines(ax, rows: list[Row]):
    """One dashed line per distinct reference (its noise floor); returns how many were drawn."""
    by_ref = {}
    for r in rows:
        if r.noise_floor is not None and r.noise_floor > 0:
            by_ref.setdefault(r.reference or "reference", []).append(r.noise_floor)
    for ref, vals in sorted(by_ref.items()):
        ax.axhline(float(np.median(vals)), color="#888888", ls="--", lw=1,
                   label="noise floor" + (f" ({ref})" if len(by_ref) > 1 else ""))
    return len(by_ref)


def time_figure(kind: str, rows: list[Row], path: str, labels: dict[str, str]) -> dict:
    """Draws build_time_figure's figure to path (PNG); returns its info."""
    fig, info = build_time_figure(kind, rows, labels)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return info


def build_time_figure(kind: str, rows: list[Row], labels: dict[str, str]):
    """(figure, info): error against wall_time_s (log-log), one panel per configuration with data.

    info: {"configs": [...shown], "omitted": [...], "skipped_points": n, "points": [records of draw_points],
    "labels": [budget Text artists placed], "unlabelled": n (budgets whose label found no free place)}.
    """
    by_cfg: dict[str, list[Row]] = {}
    for r in rows:
        if r.kind == kind:
            by_cfg.setdefault(r.config_id, []).append(r)
    # Configurations where some method was run at more than one budget come first.
    def has_curve(rs):
        counts = {}
        for r in rs:
            counts[r.method] = counts.get(r.method, 0) + 1
        return max(counts.values()) > 1
    cfgs = sorted(by_cfg, key=lambda c: (not has_curve(by_cfg[c]), list(by_cfg).index(c)))
    shown, omitted = cfgs[:MAX_PANELS], cfgs[MAX_PANELS:]
    fig, axes = grid(len(shown))
    skipped = 0
    pts_all, first, rest = [], [], []  # label items: each curve's smallest and largest budget first
    for ax, cid in zip(axes, shown):
        rs = by_cfg[cid]
        for m in sorted({r.method for r in rs}, key=method_sort_key):
            mr = sorted((r for r in rs if r.method == m), key=lambda r: (r.budget or 0))
            ok = [r for r in mr if r.wall_time_s and r.wall_time_s > 0]
            st = method_style(m)
            pts = draw_points(ax, [r.wall_time_s for r in ok], ok, st, m)
            skipped += len(mr) - len(pts)
            pts_all += pts
            for i, p in enumerate(pts):
                if p["row"].budget is not None:
                    item = (ax, p["x"], p["y"], f"{p['row'].budget}", st["color"])
                    (first if i in (0, len(pts) - 1) else rest).append(item)
        _noise_lines(ax, rs)
        # The reference itself: its own error is its noise floor, reached after reference_time_s.
        refs = {(r.reference, r.reference_time_s, r.noise_floor) for r in rs
                if r.reference_time_s and r.reference_time_s > 0 and r.noise_floor and r.noise_floor > 0}
        for _, t, nf in sorted(refs, key=str):
            ax.plot([t], [nf], "*", color="#555555", ms=11, label="reference (noise floor at its run time)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("run time, pre-process excluded [s]", fontsize=8)
        ax.set_ylabel(Y_LABEL, fontsize=8)
        # Wrapped: a one-at-a-time sweep's base names every swept field.
        ax.set_title(textwrap.fill(labels.get(cid, cid), 60), fontsize=8)
        ax.grid(True, which="both", alpha=0.25)
        ax.tick_params(which="both", labelsize=7)
        log_ticks(ax, "x")
        log_ticks(ax, "y")
    legend(fig, axes, pts_all)
    # Two lines: one panel is narrower than the one-line title plus the legend.
    fig.suptitle(f"{KIND_NAME[kind]}: error against run time\n(numbers at the points: budget)", x=0.01, ha="left",
                 fontsize=10)
    placed = budget_labels.place(fig, first + rest)
    return fig, {"configs": shown, "omitted": omitted, "skipped_points": skipped, "points": pts_all,
                 "labels": placed, "unlabelled": len(first) + len(rest) - len(placed)}


def param_figure(kind: str, key: str, rows: list[Row], path: str, skip_with=()) -> dict | None:
    """Draws build_param_figure's figure to path (PNG); returns its info, or None when there is no figure."""
    out = build_param_figure(kind, key, rows, skip_with)
    if out is None:
        return None
    fig, info = out
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return info


def build_param_figure(kind: str, key: str, rows: list[Row], skip_with=()):
    """(figure, info): error against the swept value of `key`, each method at its largest budget, one panel
    per combination of the other swept values.

    None when `key` takes fewer than two values among this kind's rows, or is varied together with a field
    in skip_with (drawn already).
    """
    rs = [r for r in best_budget_rows(rows) if r.kind == kind and key in r.params]
    values = list(dict.fromkeys(_fmt(r.params[key]) for r in rs))
    if len(values) < 2 or set(covarying(key, rs)) & set(skip_with):
        return None
    numeric = all(_is_num(r.params[key]) for r in rs)
    together = covarying(key, rs)
    # Panels by the other swept values that every row has: in a one-at-a-time
    # sweep the rows varying `key` name only it, and the base names every
    # field, so they share one panel around the working point.
    common = set.intersection(*(set(r.params) for r in rs))
    groups: dict[str, list[Row]] = {}
    for r in rs:
        other = ", ".join(f"{k}={_fmt(v)}" for k, v in sorted(r.params.items())
                          if k != key and k not in together and k in common)
        groups.setdefault(other or "other parameters at their base values", []).append(r)
    names = list(groups)[:MAX_PANELS]
    fig, axes = grid(len(names))
    pts_all = []
    for ax, g in zip(axes, names):
        grs = groups[g]
        xpos = (lambda r: float(r.params[key])) if numeric else (lambda r: values.index(_fmt(r.params[key])))
        # The scale first: on a log axis the bars are drawn cut, on a linear one down to their bound.
        ys = [v for r in grs for v in (r.error, r.error_hi, r.noise_floor) if v]
        log_y = bool(ys) and min(ys) > 0 and max(ys) / min(ys) > 20
        for m in sorted({r.method for r in grs}, key=method_sort_key):
            mr = sorted((r for r in grs if r.method == m), key=xpos)
            pts_all += draw_points(ax, [xpos(r) for r in mr], mr, method_style(m), m, log_y)
        nf = {}
        for r in grs:
            if r.noise_floor is not None:
                nf.setdefault(xpos(r), []).append(r.noise_floor)
        if nf:
            xs = sorted(nf)
            ax.plot(xs, [float(np.median(nf[x])) for x in xs], "--", color="#888888", lw=1, label="noise floor")
        if log_y:
            ax.set_yscale("log")
        if numeric:
            xv = [xpos(r) for r in grs]
            if min(xv) > 0 and max(xv) / min(xv) > 20:
                ax.set_xscale("log")
        else:
            ax.set_xticks(range(len(values)), values, fontsize=7)
        ax.set_xlabel(key, fontsize=8)
        ax.set_ylabel(Y_LABEL, fontsize=8)
        ax.set_title(textwrap.fill(g, 60), fontsize=8)
        ax.grid(True, which="both", alpha=0.25)
        ax.tick_params(which="both", labelsize=7)
        if ax.get_yscale() == "log":
            log_ticks(ax, "y")
        if ax.get_xscale() == "log":
            log_ticks(ax, "x")
    legend(fig, axes, pts_all)
    fig.suptitle(f"{KIND_NAME[kind]}: error against {key}"
                 + (f"\n(varied together with {', '.join(together)})" if together else ""),
                 x=0.01, ha="left", fontsize=10)  # left: clear of the legend at the right
    return fig, {"groups": names, "omitted": list(groups)[MAX_PANELS:], "numeric": numeric, "together": together,
                 "points": pts_all}


def covarying(key: str, rows: list[Row]) -> list[str]:
    """Swept fields whose value is a one-to-one function of key's (an axis of several fields varied together)."""
    out = []
    others = {k for r in rows for k in r.params if k != key}
    for k in sorted(others):
        fwd, back = {}, {}
        ok = True
        for r in rows:
            if k not in r.params:
                ok = False
                break
            a, b = _fmt(r.params[key]), _fmt(r.params[k])
            if fwd.setdefault(a, b) != b or back.setdefault(b, a) != a:
                ok = False
                break
        if ok and len(fwd) > 1:
            out.append(k)
    return out
