"""Turns a compare output folder into report/index.html + PNG figures.

Order of work: load and validate everything (results table, every EXR the
table names), then draw, then write the page. Bad input raises ReportError
before any figure is written.
"""
from __future__ import annotations

import math
import os
import re

from . import paper
from .errors import ReportError
from .exr import ExrData, read_exr
from .loader import KIND_NAME, Dataset, Row, best_budget_rows, fmt_interval, fmt_value, load, method_sort_key
from .model import CHANNEL, RESOLVE_FRACTION, RESOLVE_WIDTH, Figure, Report, config_label  # noqa: F401 (re-exported)

MAX_MAP_CONFIGS = 12   # maps for at most this many configurations per kind


def _safe(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", s)


def _load_exrs(ds: Dataset) -> dict[str, ExrData]:
    """Reads and checks every EXR the table names; keeps metadata and shapes only (maps re-read what they draw,
    so a large sweep's images are never all in memory)."""
    exrs = {}
    for r in ds.rows:
        for rel in (r.output, r.reference_output):
            if rel and rel not in exrs:
                x = read_exr(ds.path(rel))
                shape = x.channel(CHANNEL[r.kind]).shape  # ReportError naming the file if the channel is absent
                exrs[rel] = ExrData(path=x.path, channels={}, meta=x.meta, shape=shape)
    for r in ds.rows:
        if r.output and r.reference_output:
            a, b = exrs[r.output], exrs[r.reference_output]
            if a.shape != b.shape:
                raise ReportError(f"{ds.path(r.output)}: size {a.shape[1]}x{a.shape[0]} differs from its reference "
                                  f"{r.reference_output} ({b.shape[1]}x{b.shape[0]})")
    return exrs


def _values(ds: Dataset, rel: str, channel: str):
    """(values, variance or None) of one EXR, read again for drawing."""
    x = read_exr(ds.path(rel))
    return x.channel(channel), x.variance(channel)


def _check_consistency(rep: Report) -> None:
    w, f = rep.ds.metric("resolve_width", RESOLVE_WIDTH), rep.ds.metric("resolve_fraction", RESOLVE_FRACTION)
    for r in rep.ds.rows:
        what = f"row {r.index + 1} ({r.config_id} {r.kind} {r.method} {r.budget})"
        if r.error is None and r.output:
            rep.notes.append(f"{what}: no error value (the output holds non-finite values)")
        elif r.error is not None and not ((r.error_lo is None or r.error_lo <= r.error)
                                          and (r.error_hi is None or r.error <= r.error_hi)):
            rep.notes.append(f"{what}: error {r.error:.4g} lies outside its own interval "
                             f"{fmt_interval(r.error, r.error_lo, r.error_hi)}")
        if r.resolved and r.error_hi is None and r.error is not None:
            rep.notes.append(f"{what}: resolved is true but the interval is unbounded above")
        elif r.resolved is not None and r.error is not None and r.error_lo is not None and r.error_hi is not None:
            own = (r.error_hi - r.error_lo) / 2 <= max(w, f * r.error) * (1 + 1e-9)  # docs/compare-output.md
            if own != r.resolved:
                rep.notes.append(f"{what}: resolved is {str(r.resolved).lower()} but its interval "
                                 f"{fmt_interval(r.error, r.error_lo, r.error_hi)} against the rule "
                                 f"({rep.resolve_rule()}) says {str(own).lower()}")
    versions = {}
    for rel, e in rep.exrs.items():
        if "code_version" in e.meta:
            versions.setdefault(e.meta["code_version"], []).append(rel)
    pv = rep.ds.provenance.get("code_version")
    for v, files in sorted(versions.items()):
        if pv is not None and v != str(pv):
            rep.notes.append(f"{len(files)} EXR(s) carry code_version {v}, the compare run {pv} (cached outputs of "
                             f"another build?): {', '.join(files[:4])}{' ...' if len(files) > 4 else ''}")


def _map_figures(rep: Report, kind: str) -> None:
    from . import maps  # matplotlib only once the input has passed validation

    ds = rep.ds
    best = [r for r in best_budget_rows(ds.rows) if r.kind == kind and r.output and r.reference_output]
    cids = list(dict.fromkeys(r.config_id for r in best))
    if len(cids) > MAX_MAP_CONFIGS:
        rep.notes.append(f"{kind} maps are drawn for the first {MAX_MAP_CONFIGS} of {len(cids)} configurations; "
                         "the table below has every number")
    for cid in cids[:MAX_MAP_CONFIGS]:
        rows = [r for r in best if r.config_id == cid]
        refs = [r.reference_output for r in rows]
        ref_rel = max(dict.fromkeys(refs), key=refs.count)  # the reference most methods were scored against
        ref_desc = next(r.reference for r in rows if r.reference_output == ref_rel) or ""
        ref_method = ref_desc.split(" ")[0] or rep.exrs[ref_rel].meta.get("method", "reference")
        rows = sorted((r for r in rows if r.reference_output == ref_rel and r.method != ref_method),
                      key=lambda r: method_sort_key(r.method))
        if not rows:
            continue
        ch = CHANNEL[kind]
        ref_values, var = _values(ds, ref_rel, ch)
        panels = [maps.Panel(f"{ref_method} (reference)", ref_values, None if var is None else var.clip(0) ** 0.5,
                             rows[0].reference or "")]
        for r in rows:
            note = f"error {fmt_interval(r.error, r.error_lo, r.error_hi)}" if r.error is not None else "no error value"
            panels.append(maps.Panel(f"{r.method} ({r.budget_unit}={r.budget})", _values(ds, r.output, ch)[0],
                                     note=note + ("" if r.resolved or r.error is None else " (not resolved)")))
        fname = f"map_{kind}_{_safe(cid)}.png"
        label = config_label(ds, cid)
        geom = ds.scenes.get(cid, {}).get("psi") if kind == "psi" else None
        axis_bins = _axis_bins(ds, geom) if kind == "psi" else 0
        excluded_r = axis_bins * float(geom["r_max"]) / float(geom["nr"]) if axis_bins and geom and geom.get("nr") else 0
        scale = maps.draw(kind, panels, os.path.join(rep.out_dir, fname), label, geom, axis_bins)
        regions = sorted({r.region for r in rows if r.region})
        what = ("Ψ(z, r), z along the horizontal axis, r mirrored about the beam axis" if kind == "psi"
                else "the medium channel of the camera image")
        if scale.log:
            top = (f"one logarithmic colour scale from {scale.vmin:.3g} ({maps.FLOOR:g} × the reference's "
                   f"{maps.TOP_PERCENTILE:g}th percentile; lower values in the darkest colour) to {scale.vmax:.3g} "
                   f"(the largest {maps.TOP_PERCENTILE:g}th percentile of any panel; brighter elements, e.g. the "
                   "reference's fireflies, saturate)")
        else:
            top = f"one linear colour scale ({scale.vmin:.3g} to {scale.vmax:.3g}; the reference has no positive value)"
        caption = (f"{what}. Top: reference and methods on {top}, in {maps.VALUE_UNIT[kind]} ({maps.UNIT_NOTE}). "
                   "Above each method its error (relative RMS, noise taken out) with its 95% interval. Bottom: "
                   f"signed error (x − ref) / rms(ref), clipped at ±{scale.err_lim:.3g} (99th percentile of |error| "
                   "over the scored region), red = too bright; under the reference its own standard error on the "
                   "same scale. The maps show every element; the error numbers are over: "
                   f"{'; '.join(regions) or 'region not stated'}"
                   + (f" (dotted lines: r = ±{excluded_r:.3g}, the excluded axis bins)" if excluded_r else "") + ".")
        rep.figures.append(Figure(fname, f"{kind} maps", label, caption, cid, kind))


def _axis_bins(ds, geom) -> int:
    """The r bins left out at the axis, as compare's metrics.cpp counts them:
    psi_axis_bins if the sweep gives it, else the bins whose inner edge lies
    inside psi_axis_radius (default 0.1)."""
    bins = ds.metric("psi_axis_bins", -1)
    if bins >= 0:
        return int(bins)
    if not geom or not geom.get("nr") or not geom.get("r_max"):
        return 0
    nr, dr = int(geom["nr"]), float(geom["r_max"]) / float(geom["nr"])
    radius = ds.metric("psi_axis_radius", 0.1)
    return min(nr, math.ceil(radius / dr * (1 - 1e-12))) if radius > 0 and dr > 0 else 0


def _points_caption(rep: Report, info: dict) -> str:
    from .points import CUT

    pts = info["points"]
    n_un = sum(not p["filled"] for p in pts)
    out = (f"Bars: the 95% interval of the error. Filled: resolved ({rep.resolve_rule()}); hollow: not resolved, "
           f"the interval too wide to rank the method ({n_un} of {len(pts)} points).")
    if any(p["open"] for p in pts):
        out += " A caret at a bar's top: the interval is unbounded above (the reference too noisy to bound it)."
    if any(p["cut"] for p in pts):
        out += f" A caret at a bar's foot: the interval reaches further down, cut at 1/{CUT:g} of the value."
    if any(p["shape"] == "upper" for p in pts):
        out += " An error of 0 is drawn at its interval's upper end."
    return out


def _curve_figures(rep: Report) -> None:
    from . import curves

    ds = rep.ds
    labels = {c: config_label(ds, c) for c in ds.config_ids()}
    for kind in ("psi", "image"):
        if not any(r.kind == kind for r in ds.rows):
            continue
        fname = f"time_{kind}.png"
        info = curves.time_figure(kind, ds.rows, os.path.join(rep.out_dir, fname), labels)
        cap = ("Error (relative RMS with both inputs' noise taken out) against the method's run time (pre-process "
               "excluded; how it was timed is in the table), log axes; one curve per method over its budgets, the "
               "number beside a point is its budget (left out where it would overlap another label or a point). "
               + _points_caption(rep, info) + " Dashed: the reference's noise floor, the relative RMS its own noise "
               "alone gives (the error, with that noise taken out, may lie below it); star: the reference run itself, "
               "at its run time and its noise floor.")
        if info["omitted"]:
            cap += f" {len(info['omitted'])} further configuration(s) not drawn."
        if info["skipped_points"]:
            cap += (f" {info['skipped_points']} row(s) are not drawn: no positive run time, no error value, or an "
                    "error of 0 with no upper bound (nothing to place on a log axis).")
        rep.figures.append(Figure(fname, "time", f"{KIND_NAME[kind]}: error against run time", cap, None, kind))
    drawn = {"psi": [], "image": []}
    for key in ds.param_keys():
        for kind in ("psi", "image"):
            fname = f"param_{kind}_{_safe(key)}.png"
            info = curves.param_figure(kind, key, ds.rows, os.path.join(rep.out_dir, fname), drawn[kind])
            if info is None:
                continue
            drawn[kind].append(key)
            cap = (f"Error (relative RMS with both inputs' noise taken out) against {key}, each method at its "
                   "largest budget; one panel per combination of the other swept values. " + _points_caption(rep, info)
                   + " Dashed: the reference's noise floor.")
            if info["omitted"]:
                cap += f" {len(info['omitted'])} further panel(s) not drawn."
            rep.figures.append(Figure(fname, "param", f"{KIND_NAME[kind]}: error against {key}", cap, None,
                                      kind))


def build(folder: str, out_dir: str | None = None, command: str | None = None) -> str:
    """Builds the report; returns the path of index.html. Raises ReportError on bad input.

    command: how the report was invoked, shown on the page (default: the equivalent CLI call).
    """
    from . import html

    ds = load(folder)
    exrs = _load_exrs(ds)
    out_dir = out_dir or os.path.join(folder, "report")
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as e:
        raise ReportError(f"{out_dir}: cannot create report folder: {e.strerror}") from None
    rep = Report(ds=ds, out_dir=out_dir, exrs=exrs,
                 command=command or f"python -m reports {folder} --out {out_dir}")
    _check_consistency(rep)
    rep.paper = paper.compare(ds)
    for kind in ("psi", "image"):
        _map_figures(rep, kind)
    _curve_figures(rep)
    return html.write(rep)
