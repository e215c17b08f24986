"""The report page: one static index.html (inline CSS, one small inline sort script) beside its PNGs.

The page leads with each row's `error` (relative RMS with both inputs' noise
taken out) and its 95% interval; `resolved` says whether the interval is
narrow enough to rank the method. Every number cell carries data-field /
data-value with the exact value from the results table (repr of the float),
so tests and scripts can read the page back without parsing formatted text
(tables.py).
"""
from __future__ import annotations

import datetime
import json
import os

from .model import Figure, Report, config_label
from .loader import KIND_NAME, best_budget_rows, fmt_interval, interval_below, method_sort_key
from .tables import SORT_SCRIPT, e, num, pivot_tables, results_table

CSS = """
body{font-family:system-ui,sans-serif;margin:1.5em auto;max-width:1500px;padding:0 1em;color:#222}
h1{font-size:1.5em} h2{margin-top:1.8em;border-bottom:1px solid #ccc} h3{font-size:1.05em}
table{border-collapse:collapse;font-size:.82em;margin:.5em 0}
td,th{border:1px solid #ccc;padding:2px 6px;vertical-align:top} th{background:#f0f0f0}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
tr.unresolved td{background:#fff4d6} tr.unknown td{background:#f4f4f4} tr.broken td{background:#fde0e0}
table.sortable th{cursor:pointer}
th[aria-sort=ascending]::after{content:" ▲"} th[aria-sort=descending]::after{content:" ▼"}
td.unresolved,.unresolved-text{color:#777;font-style:italic}
.flag{font-weight:bold;color:#a05a00} .ok{color:#1a7a1a} .bad{color:#b00020;font-weight:bold}
figure{margin:1em 0} figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.85em;color:#444;max-width:1100px}
pre{background:#f7f7f7;padding:.5em;overflow-x:auto;font-size:.8em}
.note{background:#fff4d6;padding:.4em .8em;border-left:4px solid #e0a000}
"""


def _figure(f: Figure) -> str:
    return (f'<figure id="fig-{e(os.path.splitext(f.file)[0])}"><img src="{e(f.file)}" alt="{e(f.title)}">'
            f"<figcaption><b>{e(f.title)}.</b> {e(f.caption)}</figcaption></figure>")


def _paper_section(rep: Report) -> str:
    p = rep.paper
    if p is None or not p.applies:
        return f"<h2 id=\"paper\">The paper's numbers</h2><p>Not shown: {e(p.why if p else '')}.</p>"
    out = [f"<h2 id=\"paper\">The paper's numbers</h2><p>Shown because {e(p.why)}. The paper prints two digits and "
           "its exact setup is not recoverable, so a measured value counts as matching when it lies within ±0.05 "
           "of the published one. Measured: the error with both inputs' noise taken out (the paper treats its "
           "reference as exact), with its 95% interval; rel. RMS beside it includes the reference's noise. Each "
           "method at its largest budget.</p>"]
    if p.lines:
        out.append("<table id=\"paper-table\"><tr><th>configuration</th><th>quantity</th><th>method</th>"
                   "<th>paper</th><th>measured error</th><th>95% interval</th><th>rel. RMS</th><th>noise floor</th>"
                   "<th>verdict</th></tr>")
        for ln in p.lines:
            cls = "ok" if ln.verdict.startswith("matches") and "NOT" not in ln.verdict else "bad"
            quantity = "Ψ RMS vs photon counting" if ln.kind == "psi" else "image RMS vs path tracing"
            r = ln.row
            interval = fmt_interval(r.error, r.error_lo, r.error_hi) if r and r.error is not None else "–"
            out.append(f"<tr data-config=\"{e(ln.config_id)}\" data-kind=\"{e(ln.kind)}\" "
                       f"data-method=\"{e(ln.method)}\"><td>{e(config_label(rep.ds, ln.config_id))}</td><td>{quantity}</td>"
                       f"<td>{e(ln.method)}</td>" + num("published", ln.published, "{:.2f}")
                       + num("measured", ln.measured, "{:.3f}")
                       + f"<td class=\"num\">{e(interval[interval.find('['):] if '[' in interval else '–')}</td>"
                       + num("rel_rms", r.rel_rms if r else None, "{:.3f}")
                       + num("noise_floor", r.noise_floor if r else None)
                       + f"<td class=\"{cls}\">{e(ln.verdict)}</td></tr>")
        out.append("</table>")
    out.append("<ul>" + "".join(f"<li>{e(s)}</li>" for s in p.statements) + "</ul>")
    for cid, d in p.phase_desc.items():
        out.append(f"<p>Phase function and beam of {e(cid)} (how \"dθ = 40 degs\" was mapped): "
                   f"<code>{e(json.dumps(d, sort_keys=True))}</code></p>")
    return "\n".join(out)


def _provenance(rep: Report) -> str:
    ds = rep.ds
    pv = ds.provenance
    out = ["<h2 id=\"provenance\">What produced these numbers</h2>"]
    cmd = pv.get("command")
    out.append(f"<h3>Command</h3><pre id=\"command\">{e(cmd if cmd is not None else '(not recorded)')}</pre>"
               f"<p>This report: <code>{e(rep.command)}</code> (in <code>{e(os.getcwd())}</code>).</p>")
    out.append("<table id=\"provenance-table\">")
    for k, v in pv.items():
        if k == "command":
            continue
        out.append(f"<tr><th>{e(k)}</th><td>{e(v if not isinstance(v, (dict, list)) else json.dumps(v))}</td></tr>")
    out.append(f"<tr><th>results table</th><td>{e(ds.source)} ({len(ds.rows)} rows)</td></tr></table>")
    out.append(f"<h3>Sweep file (as run)</h3><pre>{e(json.dumps(ds.sweep, indent=2))}</pre>")
    out.append("<h3>Scenes of the configurations</h3>")
    for cid in ds.config_ids():
        sc = ds.scenes.get(cid)
        body = json.dumps(sc, indent=2) if sc else "(configs/%s/scene.json missing)" % cid
        out.append(f"<details><summary>{e(config_label(ds, cid))}</summary><pre>{e(body)}</pre></details>")
    keys = ["method", "tool", "seed", "samples", "code_version", "wall_time_s", "preprocess_s"]
    out.append("<h3>Every EXR compared, with its metadata</h3><table id=\"exr-table\"><tr><th>file</th>"
               + "".join(f"<th>{k}</th>" for k in keys) + "<th>other metadata</th></tr>")
    for rel, x in sorted(rep.exrs.items()):
        other = "; ".join(f"{k}={v}" for k, v in sorted(x.meta.items()) if k not in keys and len(v) <= 80)
        out.append(f"<tr><td>{e(rel)}</td>" + "".join(f"<td>{e(x.meta.get(k, '–'))}</td>" for k in keys)
                   + f"<td>{e(other)}</td></tr>")
    out.append("</table>")
    return "\n".join(out)


def ranking(rows) -> list:
    """One configuration's rows of one kind ranked by error, best first; rows without an error value last."""
    return sorted(rows, key=lambda r: (r.error is None, r.error if r.error is not None else 0.0,
                                       method_sort_key(r.method)))


def _ranked(rows) -> str:
    """"proposed 0.12 [0.10, 0.14] < direct 0.31 [0.29, 0.33] ≈ single 0.33 [...]": "<" where the two intervals
    are disjoint, "≈" where they overlap; unresolved entries in grey italics."""
    out = []
    for i, r in enumerate(rows):
        if i:
            prev = rows[i - 1]
            out.append(" &lt; " if prev.error is not None and r.error is not None and interval_below(prev, r)
                       else (" ≈ " if r.error is not None else "; "))
        text = f"{r.method} " + (fmt_interval(r.error, r.error_lo, r.error_hi) if r.error is not None
                                 else "no error value")
        out.append(f"<span class=\"unresolved-text\">{e(text)} (not resolved)</span>" if r.error is not None
                   and not r.resolved else e(text))
    return "".join(out)


def _summary(rep: Report) -> str:
    rows = rep.ds.rows
    flags = [rep.flag(r) for r in rows]
    n_un, n_unk, n_broken = flags.count("unresolved"), flags.count("unknown"), flags.count("broken")
    best = best_budget_rows(rows)
    out = [f"<p>{len(rep.ds.config_ids())} configuration(s), {len(rows)} result row(s); methods: "
           f"{e(', '.join(rep.ds.methods()))}. The error is the relative RMS with both inputs' noise taken out, "
           "with its 95% interval. <span class=\"flag\">" + str(n_un) + "</span> row(s) are not resolved "
           f"(resolved: {e(rep.resolve_rule())}): their interval is too wide to rank the method"
           f"{f'; {n_unk} do not say' if n_unk else ''}."
           + (f" <span class=\"bad\">{n_broken} row(s) have no error value: the method's output is not finite."
              "</span>" if n_broken else "") + "</p>"]
    for kind in ("psi", "image"):
        kr = [r for r in best if r.kind == kind]
        if not kr:
            continue
        out.append(f"<p>{e(KIND_NAME[kind])}: methods ranked by error at each method's largest budget, best first "
                   "(“&lt;” where the two 95% intervals are disjoint, “≈” where they overlap and the order is not "
                   "resolved):</p><ul class=\"ranking\">")
        for cid in dict.fromkeys(r.config_id for r in kr):
            ranked = ranking([r for r in kr if r.config_id == cid])
            out.append(f"<li data-kind=\"{e(kind)}\" data-config=\"{e(cid)}\" "
                       f"data-ranking=\"{e(','.join(r.method for r in ranked))}\">"
                       f"{e(config_label(rep.ds, cid))}: {_ranked(ranked)}</li>")
        out.append("</ul>")
    for n in rep.notes:
        out.append(f"<p class=\"note\">{e(n)}</p>")
    return "\n".join(out)


def write(rep: Report) -> str:
    ds = rep.ds
    sec = lambda s: [f for f in rep.figures if f.section == s]  # noqa: E731
    parts = [f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>beamshaft report: {e(ds.name)}"
             f"</title><style>{CSS}</style></head><body>",
             f"<h1>beamshaft comparison: {e(ds.name)}</h1>",
             f"<p>Compare output <code>{e(os.path.abspath(ds.folder))}</code>, code version "
             f"<code>{e(ds.provenance.get('code_version', '?'))}</code>; report written "
             f"{e(datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC'))}. "
             "<a href=\"#paper\">paper</a> · <a href=\"#psi-maps\">Ψ maps</a> · <a href=\"#image-maps\">images</a> · "
             "<a href=\"#time\">error vs time</a> · <a href=\"#param\">error vs parameters</a> · "
             "<a href=\"#pivot\">errors by configuration</a> · <a href=\"#results\">every number</a> · <a href=\"#provenance\">provenance</a></p>",
             "<h2>Summary</h2>", _summary(rep), _paper_section(rep),
             "<h2 id=\"psi-maps\">Ψ maps (as the paper's Fig. 3)</h2>"]
    parts += [_figure(f) for f in sec("psi maps")] or ["<p>No Ψ results in this sweep.</p>"]
    parts.append("<h2 id=\"image-maps\">Images and error maps (as the paper's Fig. 4)</h2>")
    parts += [_figure(f) for f in sec("image maps")] or ["<p>No image results in this sweep.</p>"]
    parts.append("<h2 id=\"time\">Error against run time</h2>")
    parts += [_figure(f) for f in sec("time")] or ["<p>No run times recorded.</p>"]
    parts.append("<h2 id=\"param\">Error against each swept parameter</h2>")
    parts += [_figure(f) for f in sec("param")] or ["<p>No parameter takes more than one value in this sweep.</p>"]
    parts.append("<h2 id=\"every-number\">Every number</h2>"
                 "<p>Click a column header to sort by it. Error = the relative RMS error with both inputs' noise "
                 "taken out, sqrt((rel. RMS² − noise floor² − method noise²) / (1 − noise floor²)), with its 95% "
                 f"interval (“∞)”: the reference is too noisy to bound it above); resolved: {e(rep.resolve_rule())}. "
                 "Grey italics (pivot) and highlighted rows (full table): not resolved, the interval too wide to "
                 "rank the method. rel. RMS = ||x − ref|| / ||ref|| over the stated region, the reference's noise "
                 "included, with ± s.e. its standard error; noise floor = relative RMS of the reference's own "
                 "standard error; max/p95 rel. = maximum and 95th percentile of the per-element relative error; "
                 "method noise = the same as the noise floor for the method's own standard error (Monte Carlo "
                 "methods); run time = the minimum of the timed repeats, measured as stated. Figures of this "
                 "report: "
                 + ", ".join(f"<a href=\"#fig-{e(os.path.splitext(f.file)[0])}\">{e(f.file)}</a>" for f in rep.figures)
                 + ".</p>")
    parts.append("<div id=\"pivot\">" + pivot_tables(rep) + "</div>")
    parts.append("<h3 id=\"results-all\">Every results row</h3>" + results_table(rep))
    parts.append(_provenance(rep))
    parts.append(f"<script>{SORT_SCRIPT}</script></body></html>\n")
    path = os.path.join(rep.out_dir, "index.html")
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(parts))
    os.replace(tmp, path)
    return path
