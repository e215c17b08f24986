"""The report page: one static index.html (inline CSS, no JavaScript) beside its PNGs.

Every number cell carries data-field / data-value with the exact value from
the results table (repr of the float), so tests and scripts can read the page
back without parsing formatted text.
"""
from __future__ import annotations

import datetime
import html
import json
import os

from .builder import Figure, Report, config_label
from .loader import KIND_NAME, best_budget_rows

CSS = """
body{font-family:system-ui,sans-serif;margin:1.5em auto;max-width:1500px;padding:0 1em;color:#222}
h1{font-size:1.5em} h2{margin-top:1.8em;border-bottom:1px solid #ccc} h3{font-size:1.05em}
table{border-collapse:collapse;font-size:.82em;margin:.5em 0}
td,th{border:1px solid #ccc;padding:2px 6px;vertical-align:top} th{background:#f0f0f0}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
tr.notabove td{background:#fff4d6} tr.unknown td{background:#f4f4f4} tr.broken td{background:#fde0e0}
.flag{font-weight:bold;color:#a05a00} .ok{color:#1a7a1a} .bad{color:#b00020;font-weight:bold}
figure{margin:1em 0} figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.85em;color:#444;max-width:1100px}
pre{background:#f7f7f7;padding:.5em;overflow-x:auto;font-size:.8em}
.note{background:#fff4d6;padding:.4em .8em;border-left:4px solid #e0a000}
"""
FLAG_TEXT = {"above": "", "not above": "not clearly above noise floor", "unknown": "no noise estimate",
             "broken": "no error value: output not finite"}


def e(s) -> str:
    return html.escape("" if s is None else str(s))


def num(field: str, v, fmt: str = "{:.4g}") -> str:
    if v is None:
        return f'<td class="num" data-field="{field}" data-value="">–</td>'
    return f'<td class="num" data-field="{field}" data-value="{v!r}">{e(fmt.format(v))}</td>'


def _f(v):
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _figure(f: Figure) -> str:
    return (f'<figure id="fig-{e(os.path.splitext(f.file)[0])}"><img src="{e(f.file)}" alt="{e(f.title)}">'
            f"<figcaption><b>{e(f.title)}.</b> {e(f.caption)}</figcaption></figure>")


def _results_table(rep: Report) -> str:
    cols = ["#", "configuration", "kind", "method", "budget", "rel. RMS", "± s.e.", "noise floor", "RMS / noise",
            "noise check", "without noise", "± s.e.", "max rel.", "p95 rel.", "method noise", "run time [s]", "pre-process [s]", "seed",
            "region", "reference", "ref. time [s]", "output"]
    out = ["<table id=\"results\"><tr>" + "".join(f"<th>{e(c)}</th>" for c in cols) + "</tr>"]
    for r in rep.ds.rows:
        flag = rep.flag(r)
        cls = {"above": "", "not above": "notabove", "unknown": "unknown", "broken": "broken"}[flag]
        ratio = r.rel_rms / r.noise_floor if r.rel_rms is not None and r.noise_floor else None
        out.append(
            f'<tr id="row-{r.index + 1}" class="{cls}" data-config="{e(r.config_id)}" data-kind="{e(r.kind)}" '
            f'data-method="{e(r.method)}" data-budget="{e(r.budget)}" data-flag="{e(flag)}">'
            f"<td>{r.index + 1}</td><td>{e(config_label(rep.ds, r.config_id))}</td><td>{e(r.kind)}</td>"
            f"<td>{e(r.method)}</td><td class=\"num\">{e(r.budget)} {e(r.budget_unit or '')}</td>"
            + num("rel_rms", r.rel_rms) + num("rel_rms_se", _f(r.extra.get("rel_rms_se")), "{:.2g}")
            + num("noise_floor", r.noise_floor) + num("ratio", ratio, "{:.3g}")
            + f'<td class="flag">{e(FLAG_TEXT[flag])}</td>'
            + num("rel_bias", _f(r.extra.get("rel_bias"))) + num("rel_bias_se", _f(r.extra.get("rel_bias_se")), "{:.2g}")
            + num("max_rel", r.max_rel) + num("p95_rel", r.p95_rel) + num("method_noise", _f(r.extra.get("method_noise")))
            + num("wall_time_s", r.wall_time_s) + num("preprocess_s", r.preprocess_s)
            + f"<td class=\"num\">{e(r.extra.get('seed') if r.extra.get('seed') is not None else '–')}</td>"
            + f"<td>{e(r.region)}</td><td>{e(r.reference)}</td>" + num("reference_time_s", r.reference_time_s)
            + f"<td>{e(r.output)}</td></tr>")
    out.append("</table>")
    return "\n".join(out)


def _paper_section(rep: Report) -> str:
    p = rep.paper
    if p is None or not p.applies:
        return f"<h2 id=\"paper\">The paper's numbers</h2><p>Not shown: {e(p.why if p else '')}.</p>"
    out = [f"<h2 id=\"paper\">The paper's numbers</h2><p>Shown because {e(p.why)}. The paper prints two digits and "
           "its exact setup is not recoverable, so a measured value counts as matching when it lies within ±0.05 "
           "of the published one. Each method at its largest budget.</p>"]
    if p.lines:
        out.append("<table id=\"paper-table\"><tr><th>configuration</th><th>quantity</th><th>method</th>"
                   "<th>paper</th><th>measured</th><th>± s.e.</th><th>noise floor</th><th>verdict</th></tr>")
        for ln in p.lines:
            cls = "ok" if ln.verdict.startswith("matches") and "NOT" not in ln.verdict else "bad"
            quantity = "Ψ RMS vs photon counting" if ln.kind == "psi" else "image RMS vs path tracing"
            out.append(f"<tr data-config=\"{e(ln.config_id)}\" data-kind=\"{e(ln.kind)}\" "
                       f"data-method=\"{e(ln.method)}\"><td>{e(config_label(rep.ds, ln.config_id))}</td><td>{quantity}</td>"
                       f"<td>{e(ln.method)}</td>" + num("published", ln.published, "{:.2f}")
                       + num("measured", ln.measured, "{:.3f}")
                       + num("rel_rms_se", _f(ln.row.extra.get("rel_rms_se")) if ln.row else None, "{:.2g}")
                       + num("noise_floor", ln.row.noise_floor if ln.row else None)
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


def _summary(rep: Report) -> str:
    rows = rep.ds.rows
    flags = [rep.flag(r) for r in rows]
    n_not = flags.count("not above")
    n_unk = flags.count("unknown")
    n_broken = flags.count("broken")
    best = best_budget_rows(rows)
    out = [f"<p>{len(rep.ds.config_ids())} configuration(s), {len(rows)} result row(s); methods: "
           f"{e(', '.join(rep.ds.methods()))}. <span class=\"flag\">{n_not}</span> row(s) are not clearly above the "
           f"reference's noise floor (rel. RMS ≤ {rep.noise_factor:g} × noise floor)"
           f"{f', {n_unk} have no noise estimate' if n_unk else ''}: "
           "their error says more about the reference than about the method."
           + (f" <span class=\"bad\">{n_broken} row(s) have no error value: the method's output is not finite."
              "</span>" if n_broken else "") + "</p>"]
    for kind in ("psi", "image"):
        ms = {}
        for r in best:
            if r.kind == kind and r.rel_rms is not None:
                ms.setdefault(r.method, []).append(r.rel_rms)
        if ms:
            parts = ", ".join(f"{m} {min(v):.3g}–{max(v):.3g}" if len(v) > 1 else f"{m} {v[0]:.3g}"
                              for m, v in sorted(ms.items(), key=lambda kv: sum(kv[1]) / len(kv[1])))
            out.append(f"<p>{e(KIND_NAME[kind])} rel. RMS at each method's largest budget, best first: "
                       f"{e(parts)}.</p>")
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
             "<a href=\"#results\">every number</a> · <a href=\"#provenance\">provenance</a></p>",
             "<h2>Summary</h2>", _summary(rep), _paper_section(rep),
             "<h2 id=\"psi-maps\">Ψ maps (as the paper's Fig. 3)</h2>"]
    parts += [_figure(f) for f in sec("psi maps")] or ["<p>No Ψ results in this sweep.</p>"]
    parts.append("<h2 id=\"image-maps\">Images and error maps (as the paper's Fig. 4)</h2>")
    parts += [_figure(f) for f in sec("image maps")] or ["<p>No image results in this sweep.</p>"]
    parts.append("<h2 id=\"time\">Error against run time</h2>")
    parts += [_figure(f) for f in sec("time")] or ["<p>No run times recorded.</p>"]
    parts.append("<h2 id=\"param\">Error against each swept parameter</h2>")
    parts += [_figure(f) for f in sec("param")] or ["<p>No parameter takes more than one value in this sweep.</p>"]
    parts.append("<h2 id=\"every-number\">Every number, with the noise floor next to it</h2>"
                 "<p>Rows highlighted are not clearly above the reference's noise floor (rel. RMS ≤ "
                 f"{rep.noise_factor:g} × noise floor): the method may be better than the number says. "
                 "rel. RMS = ||x − ref|| / ||ref|| over the "
                 "stated region; max/p95 rel. = maximum and 95th percentile of the per-element relative error; noise "
                 "floor = relative RMS of the reference's own standard error; ± s.e. = standard error of rel. RMS "
                 "from the noise of both inputs; without noise = sqrt((rel. RMS² − noise floor² − method noise²) / "
                 "(1 − noise floor²)), the method's own error with both inputs' noise taken out, with its "
                 "standard error: the number to read where a row is not clearly above the noise; "
                 "method noise = the same as the noise floor for the "
                 "method's own standard error (Monte Carlo methods). Figures of this report: "
                 + ", ".join(f"<a href=\"#fig-{e(os.path.splitext(f.file)[0])}\">{e(f.file)}</a>" for f in rep.figures)
                 + ".</p>")
    parts.append(_results_table(rep))
    parts.append(_provenance(rep))
    parts.append("</body></html>\n")
    path = os.path.join(rep.out_dir, "index.html")
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(parts))
    os.replace(tmp, path)
    return path
