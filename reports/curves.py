"""Line plots: error against run time, and error against each swept parameter.

Both draw one curve per method and the reference's noise floor as a dashed
grey line; a point whose error is not clearly above the noise floor
(above_noise false) is drawn hollow, since its value measures the reference's
noise more than the method.
"""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")  # reports never open a window; must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import ticker
import numpy as np

from .loader import KIND_NAME, Row, best_budget_rows, fmt_value as _fmt, is_num as _is_num, method_sort_key

MAX_PANELS = 9


def method_style(method: str) -> dict:
    palette = {"photon_count": "#7f7f7f", "pathtracer": "#000000", "single": "#1f77b4",
               "direct": "#ff7f0e", "proposed": "#d62728"}
    markers = {"pathtracer": "s", "single": "^", "direct": "v", "proposed": "o"}
    if method in palette:
        return {"color": palette[method], "marker": markers.get(method, "o")}
    extra = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]
    return {"color": extra[sum(map(ord, method)) % len(extra)], "marker": "D"}


def _grid(n: int, w: float = 4.4, h: float = 3.4):
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(w * cols + 1.8, h * rows + 0.6), squeeze=False, layout="constrained")
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def _se(r: Row) -> float:
    v = r.extra.get("rel_rms_se")
    return float(v) if _is_num(v) else 0.0


def _points(ax, xs, ys, flags, style, label, yerr=None):
    ax.plot(xs, ys, "-", color=style["color"], marker=style["marker"], ms=6, mew=1.3, lw=1.3, label=label)
    if yerr is not None and any(e > 0 for e in yerr):  # standard error of rel_rms (rel_rms_se)
        lo = [min(e, 0.999 * y) for e, y in zip(yerr, ys)]  # keep the bar on a log axis
        ax.errorbar(xs, ys, yerr=[lo, yerr], fmt="none", ecolor=style["color"], elinewidth=0.9, capsize=2)
    for x, y, f in zip(xs, ys, flags):
        if f is False:  # hollow: not clearly above the noise floor
            ax.plot([x], [y], style["marker"], color=style["color"], ms=6, mfc="white", mew=1.3)


def _log_ticks(ax, axis: str) -> None:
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


def _bias(r: Row):
    v = r.extra.get("rel_bias")
    return float(v) if _is_num(v) and v > 0 else None


def _legend(fig, axes, any_hollow: bool, any_bias: bool = False) -> None:
    """One legend for the whole figure, outside the panels so it never hides a point."""
    seen = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    handles, labels = list(seen.values()), list(seen)
    if any_hollow:
        handles.append(plt.Line2D([], [], ls="", marker="o", color="#555555", mfc="white", mew=1.3))
        labels.append("hollow: not clearly\nabove the noise floor")
    if any_bias:
        handles.append(plt.Line2D([], [], ls="", marker="x", color="#555555", mew=1.3))
        labels.append("x: its error without\nthe noise (rel_bias)")
    fig.legend(handles, labels, fontsize=8, loc="outside right upper")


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
    """rel_rms against wall_time_s (log-log), one panel per configuration with data.

    Returns {"configs": [...shown], "omitted": [...], "skipped_points": n, "bias_points": n} for the
    caption; bias_points counts the x marks at rel_bias under points not clearly above the noise.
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
    fig, axes = _grid(len(shown))
    skipped = 0
    bias_points = 0
    for ax, cid in zip(axes, shown):
        rs = by_cfg[cid]
        for m in sorted({r.method for r in rs}, key=method_sort_key):
            mr = sorted((r for r in rs if r.method == m), key=lambda r: (r.budget or 0))
            ok = [r for r in mr if r.wall_time_s and r.wall_time_s > 0 and r.rel_rms and r.rel_rms > 0]
            skipped += len(mr) - len(ok)
            if not ok:
                continue
            _points(ax, [r.wall_time_s for r in ok], [r.rel_rms for r in ok], [r.above_noise for r in ok],
                    method_style(m), m, [_se(r) for r in ok])
            # Where the noise hides the error, the estimate without it (rel_bias) under the hollow point.
            fb = [(r.wall_time_s, b) for r in ok if r.above_noise is False and (b := _bias(r))]
            if fb:
                ax.plot([t for t, _ in fb], [b for _, b in fb], "x", color=method_style(m)["color"], ms=6, mew=1.3)
                bias_points += len(fb)
            for i, r in enumerate(ok):
                if r.budget is not None:  # alternate above/below so neighbouring budgets stay legible
                    ax.annotate(f"{r.budget}", (r.wall_time_s, r.rel_rms), textcoords="offset points",
                                xytext=(4, 3 if i % 2 == 0 else -9), fontsize=6, color=method_style(m)["color"])
        _noise_lines(ax, rs)
        # The reference itself: its own error is its noise floor, reached after reference_time_s.
        refs = {(r.reference, r.reference_time_s, r.noise_floor) for r in rs
                if r.reference_time_s and r.reference_time_s > 0 and r.noise_floor and r.noise_floor > 0}
        for _, t, nf in sorted(refs, key=str):
            ax.plot([t], [nf], "*", color="#555555", ms=11, label="reference (noise floor at its run time)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("run time, pre-process excluded [s]", fontsize=8)
        ax.set_ylabel("relative RMS error", fontsize=8)
        ax.set_title(labels.get(cid, cid), fontsize=8)
        ax.grid(True, which="both", alpha=0.25)
        ax.tick_params(which="both", labelsize=7)
        _log_ticks(ax, "x")
        _log_ticks(ax, "y")
    _legend(fig, axes, any(r.above_noise is False for r in rows if r.kind == kind and r.config_id in shown),
            bias_points > 0)
    # Two lines: one panel is narrower than the one-line title plus the legend.
    fig.suptitle(f"{KIND_NAME[kind]}: error against run time\n(numbers at the points: budget)", x=0.01, ha="left",
                 fontsize=10)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return {"configs": shown, "omitted": omitted, "skipped_points": skipped, "bias_points": bias_points}


def param_figure(kind: str, key: str, rows: list[Row], path: str, skip_with=()) -> dict | None:
    """rel_rms against the swept value of `key`, one panel per combination of the other swept values.

    Returns None when `key` takes fewer than two values among this kind's rows, or is varied together
    with a field in skip_with (drawn already).
    """
    rs = [r for r in best_budget_rows(rows) if r.kind == kind and key in r.params]
    values = list(dict.fromkeys(_fmt(r.params[key]) for r in rs))
    if len(values) < 2 or set(covarying(key, rs)) & set(skip_with):
        return None
    numeric = all(_is_num(r.params[key]) for r in rs)
    together = covarying(key, rs)
    groups: dict[str, list[Row]] = {}
    for r in rs:
        other = ", ".join(f"{k}={_fmt(v)}" for k, v in sorted(r.params.items()) if k != key and k not in together)
        groups.setdefault(other or "other parameters at their base values", []).append(r)
    names = list(groups)[:MAX_PANELS]
    fig, axes = _grid(len(names))
    for ax, g in zip(axes, names):
        grs = groups[g]
        xpos = (lambda r: float(r.params[key])) if numeric else (lambda r: values.index(_fmt(r.params[key])))
        for m in sorted({r.method for r in grs}, key=method_sort_key):
            mr = sorted((r for r in grs if r.method == m and r.rel_rms is not None), key=xpos)
            if mr:
                _points(ax, [xpos(r) for r in mr], [r.rel_rms for r in mr], [r.above_noise for r in mr],
                        method_style(m), m, [_se(r) for r in mr])
        nf = {}
        for r in grs:
            if r.noise_floor is not None:
                nf.setdefault(xpos(r), []).append(r.noise_floor)
        if nf:
            xs = sorted(nf)
            ax.plot(xs, [float(np.median(nf[x])) for x in xs], "--", color="#888888", lw=1, label="noise floor")
        ys = [r.rel_rms for r in grs if r.rel_rms] + [v for vs in nf.values() for v in vs if v]
        if ys and min(ys) > 0 and max(ys) / min(ys) > 20:
            ax.set_yscale("log")
        if numeric:
            xv = [xpos(r) for r in grs]
            if min(xv) > 0 and max(xv) / min(xv) > 20:
                ax.set_xscale("log")
        else:
            ax.set_xticks(range(len(values)), values, fontsize=7)
        ax.set_xlabel(key, fontsize=8)
        ax.set_ylabel("relative RMS error", fontsize=8)
        ax.set_title(g, fontsize=8)
        ax.grid(True, which="both", alpha=0.25)
        ax.tick_params(which="both", labelsize=7)
        if ax.get_yscale() == "log":
            _log_ticks(ax, "y")
        if ax.get_xscale() == "log":
            _log_ticks(ax, "x")
    _legend(fig, axes, any(r.above_noise is False for g in names for r in groups[g]))
    fig.suptitle(f"{KIND_NAME[kind]}: error against {key}"
                 + (f"\n(varied together with {', '.join(together)})" if together else ""),
                 x=0.01, ha="left", fontsize=10)  # left: clear of the legend at the right
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return {"groups": names, "omitted": list(groups)[MAX_PANELS:], "numeric": numeric, "together": together}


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
