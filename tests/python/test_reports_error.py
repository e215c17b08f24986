"""The report leads with `error` and its 95% interval (issue 14, part 2).

Checks: the loader reads the new row fields; an unresolved row is drawn hollow
with its interval as a bar in both line plots (the artists themselves), resolved
rows filled, above_noise playing no part; budget labels do not overlap; the
pivot tables hold one cell per (configuration, method) at the method's largest
budget with that row's numbers; the sort script sorts numbers as numbers (run
in node on the page's own cells); colour bars do not claim metres; the map
scale shows a smooth method beside a reference with fireflies; reports/ names
no machine path.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
from html.parser import HTMLParser

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgba

from conftest import ROOT
from test_reports_fixtures import make_folder

import matplotlib.pyplot as plt
from reports import curves, html as page_html, maps
from reports.builder import Report
from reports.errors import ReportError
from reports.loader import Dataset, Row, fmt_interval, load
from reports.points import HOLLOW, method_style
from reports.tables import SORT_SCRIPT


def row(method="proposed", budget=1, error=0.2, lo=0.18, hi=0.22, resolved=True, cid="c00", kind="image",
        time=None, above=True, params=None, unit="steps"):
    return Row(config_id=cid, params=params or {}, kind=kind, method=method, budget=budget, budget_unit=unit,
               rel_rms=error + 0.01, max_rel=None, p95_rel=None, noise_floor=0.02, above_noise=above,
               region="all pixels", wall_time_s=time if time is not None else 0.01 * budget, preprocess_s=0.0,
               reference="pathtracer spp=1024 seed=1", reference_time_s=10.0, output=None, reference_output=None,
               error=error, error_lo=lo, error_hi=hi, resolved=resolved, timing_repeats=5, timing="min of 5")


def report_of(rows, sweep=None) -> Report:
    for i, r in enumerate(rows):
        r.index = i
    ds = Dataset(folder="/nonexistent", sweep=sweep or {"name": "t", "metrics": {}}, provenance={}, rows=rows)
    return Report(ds=ds, out_dir="/nonexistent", exrs={})


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return make_folder(str(tmp_path_factory.mktemp("err") / "out"))


def test_loader_reads_the_error_fields(folder, tmp_path):
    ds = load(folder["folder"])
    assert ds.metric("resolve_width", -1.0) == 0.05 and ds.metric("resolve_fraction", -1.0) == 0.1
    for got, want in zip(ds.rows, folder["rows"]):
        assert (got.error, got.error_lo, got.error_hi, got.resolved, got.timing_repeats, got.timing) == \
               (want["error"], want["error_lo"], want["error_hi"], want["resolved"], want["timing_repeats"],
                want["timing"])
        assert "error" not in got.extra and "resolved" not in got.extra  # columns, not leftovers
    assert any(r.error_hi is None for r in ds.rows) and {r.resolved for r in ds.rows} == {True, False}
    # An interval without an error is not a row of the contract.
    p = str(tmp_path / "out")
    shutil.copytree(folder["folder"], p)
    t = json.load(open(os.path.join(p, "results.json")))
    t["rows"][0]["error"] = None
    json.dump(t, open(os.path.join(p, "results.json"), "w"))
    with pytest.raises(ReportError, match="row 1: error is null but its interval is not"):
        load(p)


def test_interval_text():
    assert fmt_interval(0.68, 0.66, 0.70) == "0.68 [0.66, 0.70]"
    assert fmt_interval(0.3, 0.1, None) == "0.30 [0.10, ∞)"
    assert fmt_interval(0.012, 0.004, 0.02) == "0.012 [0.004, 0.020]"
    assert fmt_interval(None, None, None) == "–"


def _by_gid(ax, gid):
    return [a for a in ax.get_children() if a.get_gid() == gid]


def _check_points(ax, rows, xs):
    """Resolved rows filled, unresolved hollow, every one with a bar from its lower to its upper bound."""
    c = to_rgba(method_style("proposed")["color"])
    (filled,) = _by_gid(ax, "proposed resolved")
    (hollow,) = _by_gid(ax, "proposed unresolved")
    assert to_rgba(filled.get_markerfacecolor()) == c and to_rgba(hollow.get_markerfacecolor()) == to_rgba(HOLLOW)
    want_hollow = [(x, r.error) for x, r in zip(xs, rows) if not r.resolved]
    want_filled = [(x, r.error) for x, r in zip(xs, rows) if r.resolved]
    assert [tuple(p) for p in hollow.get_xydata()] == want_hollow
    assert [tuple(p) for p in filled.get_xydata()] == want_filled
    (bars,) = [a for a in _by_gid(ax, "proposed interval") if isinstance(a, LineCollection)]
    segs = {tuple(map(tuple, np.round(s, 12))) for s in bars.get_segments()}
    for x, r in zip(xs, rows):
        top = r.error_hi if r.error_hi is not None else 2 * r.error  # unbounded: to twice the value, a caret
        assert tuple(map(tuple, np.round([(x, r.error_lo), (x, top)], 12))) in segs, (r.budget, segs)
    assert len(segs) == len(rows)


def test_unresolved_rows_are_drawn_hollow_with_their_interval():
    # above_noise is set against resolved on purpose: it must not decide anything.
    rows = [row(budget=1, error=0.5, lo=0.3, hi=0.8, resolved=False, above=True),
            row(budget=2, error=0.4, lo=0.2, hi=None, resolved=False, above=True),
            row(budget=4, error=0.3, lo=0.29, hi=0.31, resolved=True, above=False),
            row(budget=8, error=0.25, lo=0.245, hi=0.255, resolved=True, above=False)]
    fig, info = curves.build_time_figure("image", rows, {})
    try:
        ax = fig.axes[0]
        _check_points(ax, rows, [r.wall_time_s for r in rows])
        (caret,) = _by_gid(ax, "proposed unbounded")
        assert [tuple(p) for p in caret.get_xydata()] == [(rows[1].wall_time_s, 0.8)]
        assert [p["filled"] for p in info["points"]] == [False, False, True, True]
    finally:
        plt.close(fig)
    # The same rows as the largest budget of four configurations, against a swept parameter.
    prow = []
    for i, r in enumerate(rows):
        r.config_id, r.params, r.budget = f"c{i:02d}", {"medium.albedo": (0.2, 0.4, 0.6, 0.8)[i]}, 64
        prow.append(r)
    fig, info = curves.build_param_figure("image", "medium.albedo", prow)
    try:
        _check_points(fig.axes[0], prow, [r.params["medium.albedo"] for r in prow])
    finally:
        plt.close(fig)


def test_budget_labels_do_not_overlap():
    # Three methods with budgets crowded into a corner: the old fixed offsets put labels on top of each other.
    rows = [row(method=m, budget=b, error=0.3 + 0.004 * k + 0.001 * b, lo=0.29, hi=0.35, time=0.1 * (1 + 0.02 * b))
            for k, m in enumerate(("single", "direct", "proposed")) for b in (1, 2, 3, 4, 5, 6)]
    rows.append(row(method="proposed", budget=512, error=0.05, lo=0.04, hi=0.06, time=3.0))
    fig, info = curves.build_time_figure("image", rows, {})
    try:
        r = fig.canvas.get_renderer()
        boxes = [t.get_window_extent(r) for t in info["labels"]]
        assert len(boxes) >= 4 and info["unlabelled"] + len(boxes) == len(rows)
        for i, a in enumerate(boxes):
            for b in boxes[i + 1:]:
                assert not a.overlaps(b), (a, b)
        ax = fig.axes[0]
        px = fig.dpi / 72
        for ln in ax.get_lines():  # nor on a marker
            if ln.get_gid() and ln.get_gid().endswith("resolved"):
                for x, y in ax.transData.transform(ln.get_xydata()):
                    h = ln.get_markersize() * px / 2
                    assert not any(b.x0 < x + h and b.x1 > x - h and b.y0 < y + h and b.y1 > y - h for b in boxes)
        assert "512" in [t.get_text() for t in info["labels"]]  # the lone point keeps its label
    finally:
        plt.close(fig)


class Tables(HTMLParser):
    """Every table with an id: its header texts and rows of cells (attributes and text)."""

    def __init__(self):
        super().__init__()
        self.tables, self.script = {}, ""
        self._t = self._cell = None
        self._in_script = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table" and "id" in a:
            self._t = self.tables.setdefault(a["id"], {"attrs": a, "head": [], "rows": []})
        elif tag == "tr" and self._t is not None:
            self._t["rows"].append({"attrs": a, "cells": []})
        elif tag in ("td", "th") and self._t is not None:
            self._cell = {"attrs": a, "text": ""}
            (self._t["head"] if tag == "th" else self._t["rows"][-1]["cells"]).append(self._cell)
        elif tag == "script":
            self._in_script = True

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self._cell = None
        elif tag == "table":
            self._t = None
        elif tag == "script":
            self._in_script = False

    def handle_data(self, data):
        if self._cell is not None:
            self._cell["text"] += data
        if self._in_script:
            self.script += data


@pytest.fixture(scope="module")
def page(folder, tmp_path_factory):
    """The page of the fixture folder, without figures (html.write alone: fast)."""
    out = str(tmp_path_factory.mktemp("page"))
    rep = Report(ds=load(folder["folder"]), out_dir=out, exrs={})
    p = Tables()
    p.feed(open(page_html.write(rep), encoding="utf-8").read())
    return p


def test_pivot_has_each_methods_largest_budget(folder, page):
    best = {}
    for r in folder["rows"]:
        k = (r["kind"], r["config_id"], r["method"])
        if k not in best or r["budget"] > best[k]["budget"]:
            best[k] = r
    for kind in ("psi", "image"):
        t = page.tables[f"pivot-{kind}"]
        assert "sortable" in t["attrs"]["class"].split()
        body = [tr for tr in t["rows"] if tr["cells"] and tr["cells"][0]["attrs"] == {}]
        cells = {(tr["attrs"]["data-config"], c["attrs"]["data-method"]): c for tr in body for c in tr["cells"][1:]}
        want = {(c, m): r for (k, c, m), r in best.items() if k == kind}
        assert set(cells) == set(want) and len(cells) == sum(len(tr["cells"]) - 1 for tr in body)
        for key, c in cells.items():
            r, a = want[key], c["attrs"]
            assert int(a["data-budget"]) == r["budget"]
            assert float(a["data-value"]) == r["error"] and float(a["data-sort"]) == r["error"]
            assert float(a["data-lo"]) == r["error_lo"]
            assert (a["data-hi"] == "") if r["error_hi"] is None else (float(a["data-hi"]) == r["error_hi"])
            assert c["text"] == fmt_interval(r["error"], r["error_lo"], r["error_hi"])
            assert ("unresolved" in a["class"].split()) == (not r["resolved"]), key
    # The fixture puts an unresolved row at a largest budget, so the grey cell is exercised.
    assert any(not r["resolved"] for r in best.values())


def test_pivot_leaves_a_gap_where_a_method_did_not_run():
    rows = [row(cid="c00", method="single", budget=8, error=0.4), row(cid="c00", method="proposed", budget=8),
            row(cid="c00", method="proposed", budget=64, error=0.1, lo=0.05, hi=0.3, resolved=False),
            row(cid="c01", method="proposed", budget=16, error=0.12)]
    p = Tables()
    p.feed(page_html.pivot_tables(report_of(rows)))
    t = p.tables["pivot-image"]
    assert [h["text"] for h in t["head"]] == ["configuration", "single (steps=8)", "proposed (largest budget)"]
    body = t["rows"][1:]
    assert [len(tr["cells"]) for tr in body] == [3, 3]
    c00, c01 = body
    assert c00["cells"][2]["attrs"]["data-budget"] == "64" and "unresolved" in c00["cells"][2]["attrs"]["class"]
    assert c01["cells"][1]["attrs"]["data-sort"] == "" and c01["cells"][1]["text"] == "–"


def test_every_number_cell_has_a_numeric_sort_key(page):
    assert page.script.strip() == SORT_SCRIPT.strip()
    t = page.tables["results"]
    assert "sortable" in t["attrs"]["class"].split()
    n = 0
    for tr in t["rows"][1:]:
        for c in tr["cells"]:
            a = c["attrs"]
            if "data-value" in a:
                assert a["data-sort"] == a["data-value"]
                n += a["data-value"] != ""
        budget = tr["cells"][4]
        assert float(budget["attrs"]["data-sort"]) == float(budget["text"].split()[0])
    assert n > 10 * len(t["rows"])


def _sorted_by_click(table: dict, col: int, clicks: int) -> list[str]:
    """Runs SORT_SCRIPT in node on a stand-in DOM holding the table's cells; clicks the header `clicks` times."""
    node = shutil.which("node")
    if not node:
        pytest.skip("node not installed: the sort script is not run")
    data = {"head": [h["text"] for h in table["head"]],
            "rows": [{"id": tr["attrs"].get("id") or tr["attrs"].get("data-config"),
                      "cells": [{"sort": c["attrs"].get("data-sort"), "text": c["text"]} for c in tr["cells"]]}
                     for tr in table["rows"] if tr["cells"] and "data-sort" in str(tr["cells"])]}
    js = """
const data = JSON.parse(require("fs").readFileSync(0, "utf8"));
function el(attrs, text) {
  return {attrs: attrs, textContent: text, getAttribute(k) { return k in this.attrs ? this.attrs[k] : null; },
          setAttribute(k, v) { this.attrs[k] = String(v); }, removeAttribute(k) { delete this.attrs[k]; },
          addEventListener(ev, f) { this.click = f; }};
}
const body = {rows: data.rows.map(r => Object.assign(el({}, ""), {id: r.id,
                cells: r.cells.map(c => el(c.sort === null ? {} : {"data-sort": c.sort}, c.text))})),
              appendChild(r) { this.rows.splice(this.rows.indexOf(r), 1); this.rows.push(r); }};
const table = {tHead: {rows: [{cells: data.head.map(h => el({}, h))}]}, tBodies: [body]};
global.document = {querySelectorAll: () => [table]};
eval(SCRIPT);
for (let i = 0; i < CLICKS; i++) table.tHead.rows[0].cells[COL].click();
console.log(JSON.stringify(body.rows.map(r => r.id)));
""".replace("SCRIPT", json.dumps(SORT_SCRIPT)).replace("CLICKS", str(clicks)).replace("COL", str(col))
    res = subprocess.run([node, "-e", js], input=json.dumps(data), capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def test_sort_script_sorts_numbers_as_numbers(folder, page):
    t = page.tables["results"]
    head = [h["text"] for h in t["head"]]
    ids = {f"row-{i + 1}": r for i, r in enumerate(folder["rows"])}
    col = head.index("error [95% interval]")
    up = _sorted_by_click(t, col, 1)
    assert [ids[i]["error"] for i in up] == sorted(r["error"] for r in folder["rows"])
    down = _sorted_by_click(t, col, 2)
    assert [ids[i]["error"] for i in down] == sorted((r["error"] for r in folder["rows"]), reverse=True)
    # Budgets 1 < 4 < 16 < 64 < 256, which as text would sort "1", "16", "256", "4", "64".
    by_budget = _sorted_by_click(t, head.index("budget"), 1)
    assert [ids[i]["budget"] for i in by_budget] == sorted(r["budget"] for r in folder["rows"])
    pv = page.tables["pivot-image"]  # the pivot sorts the same way
    order = _sorted_by_click(pv, 1, 1)
    vals = {tr["attrs"]["data-config"]: tr["cells"][1]["attrs"]["data-value"] for tr in pv["rows"][1:]}
    assert [float(vals[c]) for c in order] == sorted(float(v) for v in vals.values())


def _panels(kind, fireflies=False):
    rng = np.random.default_rng(3)
    shape = (20, 12) if kind == "psi" else (32, 48)
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]]
    smooth = np.exp(-((yy - shape[0] / 2) ** 2) / 8.0) * np.exp(-xx / 10.0) + 1e-4
    ref = smooth * (1 + 0.05 * rng.standard_normal(shape))
    if fireflies:  # a path tracer's: three pixels (0.2%) ten thousand times too bright
        ref[1, 1] = ref[2, 5] = ref[3, 9] = 1e4 * smooth.max()
    return [maps.Panel("pathtracer (reference)", ref, 0.05 * smooth), maps.Panel("proposed (steps=8)", smooth)]


@pytest.mark.parametrize("kind", ["psi", "image"])
def test_colour_bars_do_not_claim_metres(kind):
    fig, _ = maps.figure(kind, _panels(kind), "t", {"z_max": 8, "r_max": 1.6, "nz": 20, "nr": 12} if kind == "psi"
                         else None)
    try:
        texts = [t.get_text() for ax in fig.axes for t in (ax.xaxis.label, ax.yaxis.label, ax.title)]
        texts += [t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text"))]
        labels = [t for t in texts if "radiance" in t or "fluence" in t]
        assert labels and all("unit" in t for t in labels), texts
        for t in texts:
            assert "m^2" not in t and "m²" not in t and "W/m" not in t, t
    finally:
        plt.close(fig)


def test_smooth_method_beside_fireflies_is_not_black():
    panels = _panels("image", fireflies=True)
    fig, scale = maps.figure("image", panels, "t")
    plt.close(fig)
    norm = scale.norm()
    smooth = panels[1].values
    # The proposed method's beam (above a tenth of its peak) sits in the upper part of the scale; on a linear
    # scale up to the fireflies it would be within 1e-4 of black.
    beam = smooth > 0.1 * smooth.max()
    assert float(np.mean(norm(smooth[beam]))) > 0.6 and float(norm(smooth.max())) > 0.9
    assert scale.log and scale.vmin == pytest.approx(maps.FLOOR * np.percentile(panels[0].values, 99.5))


def test_reports_names_no_machine_path():
    root = os.path.join(ROOT, "reports")
    files = [os.path.join(d, f) for d, _, fs in os.walk(root) for f in fs if f.endswith((".py", ".md"))]
    assert len(files) >= 10
    for p in files:
        text = open(p, encoding="utf-8").read()
        for bad in ("/work/", "../shared", "shared/paper"):
            assert bad not in text, (p, bad)
