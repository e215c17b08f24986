"""Turns a compare output folder into report/index.html + PNG figures.

Order of work: load and validate everything (results table, every EXR the
table names), then draw, then write the page. Bad input raises ReportError
before any figure is written.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

from . import paper
from .errors import ReportError
from .exr import ExrData, read_exr
from .loader import KIND_NAME, Dataset, Row, best_budget_rows, fmt_value, load, method_sort_key

MAX_MAP_CONFIGS = 12   # maps for at most this many configurations per kind
CHANNEL = {"psi": "psi", "image": "medium"}
NOISE_FACTOR = 3.0     # default of the sweep's metrics.above_noise_factor: above_noise = rel_rms > factor * noise_floor


@dataclass
class Figure:
    file: str          # relative to the report folder
    section: str       # "psi maps", "image maps", "time", "param"
    title: str
    caption: str
    config_id: str | None = None
    kind: str | None = None


@dataclass
class Report:
    ds: Dataset
    out_dir: str
    exrs: dict[str, ExrData]
    figures: list[Figure] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)    # consistency findings shown on the page
    paper: paper.PaperComparison | None = None
    command: str = ""  # the command that built this report

    @property
    def noise_factor(self) -> float:
        return self.ds.metric("above_noise_factor", NOISE_FACTOR)

    def flag(self, r: Row) -> str:
        """"above" | "not above" | "unknown" (no noise estimate) | "broken" (no error value: non-finite output)."""
        if r.rel_rms is None:
            return "broken"
        a = r.above_noise
        if a is None and r.rel_rms is not None and r.noise_floor is not None:
            a = r.rel_rms > self.noise_factor * r.noise_floor
        return "unknown" if a is None else ("above" if a else "not above")


def config_label(ds: Dataset, cid: str) -> str:
    params = next((r.params for r in ds.rows if r.config_id == cid), {})
    ps = ", ".join(f"{k}={fmt_value(v)}" for k, v in params.items())
    return f"{cid}: {ps}" if ps else cid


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
    f = rep.noise_factor
    for r in rep.ds.rows:
        if r.above_noise is not None and r.rel_rms is not None and r.noise_floor is not None:
            own = r.rel_rms > f * r.noise_floor
            if own != r.above_noise:
                rep.notes.append(f"row {r.index + 1} ({r.config_id} {r.kind} {r.method} {r.budget}): above_noise is "
                                 f"{str(r.above_noise).lower()} but rel_rms {r.rel_rms:.4g} vs {f:g} x "
                                 f"noise floor {f * r.noise_floor:.4g} says {str(own).lower()}")
        if r.rel_rms is None and r.output:
            rep.notes.append(f"row {r.index + 1} ({r.config_id} {r.kind} {r.method} {r.budget}): no error value "
                             "(the output holds non-finite values)")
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
            panels.append(maps.Panel(f"{r.method} ({r.budget_unit}={r.budget})", _values(ds, r.output, ch)[0],
                                     note=f"rel. RMS {r.rel_rms:.3f}" if r.rel_rms is not None else ""))
        fname = f"map_{kind}_{_safe(cid)}.png"
        label = config_label(ds, cid)
        geom = ds.scenes.get(cid, {}).get("psi") if kind == "psi" else None
        axis_bins = int(ds.metric("psi_axis_bins", 0)) if kind == "psi" else 0
        excluded_r = axis_bins * float(geom["r_max"]) / float(geom["nr"]) if axis_bins and geom and geom.get("nr") else 0
        scale = maps.draw(kind, panels, os.path.join(rep.out_dir, fname), label, geom, axis_bins)
        regions = sorted({r.region for r in rows if r.region})
        what = ("Ψ(z, r), z along the horizontal axis, r mirrored about the beam axis" if kind == "psi"
                else "the medium channel of the camera image")
        caption = (f"{what}. Top: reference and methods on one {'logarithmic' if scale.log else 'linear'} colour "
                   f"scale ({scale.vmin:.3g} to {scale.vmax:.3g}). Bottom: signed error (x − ref) / rms(ref), "
                   f"clipped at ±{scale.err_lim:.3g} (99th percentile of |error| over the scored region), red = "
                   "too bright; under the reference its own standard error on the same scale. The maps show every "
                   "element; the RMS "
                   f"numbers are over: {'; '.join(regions) or 'region not stated'}"
                   + (f" (dotted lines: r = ±{excluded_r:.3g}, the excluded axis bins)" if excluded_r else "") + ".")
        rep.figures.append(Figure(fname, f"{kind} maps", label, caption, cid, kind))


def _curve_figures(rep: Report) -> None:
    from . import curves

    ds = rep.ds
    labels = {c: config_label(ds, c) for c in ds.config_ids()}
    for kind in ("psi", "image"):
        if not any(r.kind == kind for r in ds.rows):
            continue
        fname = f"time_{kind}.png"
        info = curves.time_figure(kind, ds.rows, os.path.join(rep.out_dir, fname), labels)
        cap = ("Relative RMS error against the method's run time (pre-process excluded, see the table), log axes; "
               "one curve per method over its budgets, the number at each point is the budget; bars: ± the standard error "
               "of rel. RMS where the table gives one. Dashed: the "
               "reference's noise floor, below which an error cannot be resolved; star: the reference run itself, at "
               "its run time and its noise floor (its own expected error).")
        if info["bias_points"]:
            cap += (" Hollow: not clearly above the noise floor; the x below it is the same error with both "
                    "inputs' noise taken out (rel_bias), the estimate to read there.")
        if info["omitted"]:
            cap += f" {len(info['omitted'])} further configuration(s) not drawn."
        if info["skipped_points"]:
            cap += f" {info['skipped_points']} row(s) without a positive run time or error are not drawn."
        rep.figures.append(Figure(fname, "time", f"{KIND_NAME[kind]}: error against run time", cap, None, kind))
    drawn = {"psi": [], "image": []}
    for key in ds.param_keys():
        for kind in ("psi", "image"):
            fname = f"param_{kind}_{_safe(key)}.png"
            info = curves.param_figure(kind, key, ds.rows, os.path.join(rep.out_dir, fname), drawn[kind])
            if info is None:
                continue
            drawn[kind].append(key)
            cap = (f"Relative RMS error against {key}, each method at its largest budget; one panel per "
                   "combination of the other swept values; bars: ± the standard error of rel. RMS. Dashed: the "
                   "reference's noise floor.")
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
