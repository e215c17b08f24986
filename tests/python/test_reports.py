"""The report builder on fixture compare folders written by conftest.make_compare_folder.

Checks: every figure file is produced and is a real PNG, the page references
only files that exist, every number in the results and paper tables equals the
fixture's value, and bad input gives one clear line (exit 2), not a traceback.

conftest.make_compare_folder writes the first contract's fields;
test_reports_fixtures.make_folder adds those every results row now carries
(error, its 95% interval, resolved, timing_repeats, timing), so the fixtures
here are folders of today's compare.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from html.parser import HTMLParser

import pytest

from conftest import ROOT
from test_reports_fixtures import NEW_FIELDS, make_folder

import reports
from reports.loader import load
from reports.loader import fmt_interval
from reports.paper import MATCH_TOL, PUBLISHED

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
NUM_FIELDS = ("rel_rms", "rel_rms_se", "noise_floor", "max_rel", "p95_rel", "wall_time_s", "preprocess_s",
              "reference_time_s", "error", "timing_repeats")
@pytest.fixture(scope="session")
def compare_folder(tmp_path_factory):
    """A make_compare_folder folder with today's fields (test_reports_fixtures.make_folder)."""
    return make_folder(str(tmp_path_factory.mktemp("cmp_new") / "out"))


@pytest.fixture(scope="session")
def paper_folder(tmp_path_factory):
    return make_folder(str(tmp_path_factory.mktemp("paper_new") / "out"), name="paper", sigma_s_values=(0.95,),
                       noise=0.01)


class Page(HTMLParser):
    """Collects referenced files and the data-* cells of the tables."""

    def __init__(self):
        super().__init__()
        self.refs, self.rows, self.paper = [], {}, []
        self.ids, self.anchors = set(), []
        self._row = None
        self._table = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and a.get("href", "").startswith("#"):
            self.anchors.append(a["href"][1:])
        if tag == "img":
            self.refs.append(a["src"])
        if tag == "a" and not a.get("href", "#").startswith("#"):
            self.refs.append(a["href"])
        if tag == "table":
            self._table = a.get("id")
        if tag == "tr" and self._table == "results" and "id" in a:
            self._row = self.rows.setdefault(a["id"], {"attrs": a, "cells": {}})
        elif tag == "tr" and self._table == "paper-table" and "data-method" in a:
            self._row = {"attrs": a, "cells": {}}
            self.paper.append(self._row)
        elif tag == "tr":
            self._row = None
        if tag == "td" and self._row is not None and "data-field" in a:
            self._row["cells"][a["data-field"]] = a["data-value"]
            if a["data-field"] == "error":
                self._row["interval"] = (a["data-lo"], a["data-hi"])


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "reports", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


def parse(index_html: str) -> Page:
    p = Page()
    with open(index_html, encoding="utf-8") as f:
        p.feed(f.read())
    return p


@pytest.fixture(scope="session")
def built(compare_folder, tmp_path_factory):
    out = str(tmp_path_factory.mktemp("report"))
    return compare_folder, reports.build(compare_folder["folder"], out)


@pytest.fixture(scope="session")
def built_paper(paper_folder, tmp_path_factory):
    out = str(tmp_path_factory.mktemp("paper_report"))
    res = run_cli(paper_folder["folder"], "--out", out)
    assert res.returncode == 0, res.stderr
    return paper_folder, res, out


def expected_figures(rows):
    cids = list(dict.fromkeys(r["config_id"] for r in rows))
    files = [f"map_{k}_{c}.png" for k in ("psi", "image") for c in cids]
    files += ["time_psi.png", "time_image.png", "param_psi_medium.albedo.png", "param_image_medium.albedo.png"]
    return files


def test_every_figure_is_produced_and_is_a_png(built):
    fx, index = built
    out = os.path.dirname(index)
    for name in expected_figures(fx["rows"]):
        path = os.path.join(out, name)
        assert os.path.isfile(path), name
        with open(path, "rb") as f:
            head = f.read(24)
        assert head[:8] == PNG_MAGIC, name
        w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
        assert w >= 300 and h >= 200, (name, w, h)


def test_html_references_only_existing_files_and_every_figure(built):
    fx, index = built
    out = os.path.dirname(index)
    page = parse(index)
    assert page.refs, "page references no figure"
    for ref in page.refs:
        assert "://" not in ref and not os.path.isabs(ref), ref  # self-contained folder
        assert os.path.isfile(os.path.join(out, ref)), ref
    assert set(expected_figures(fx["rows"])) <= set(page.refs)
    assert sorted(p for p in os.listdir(out) if p.endswith(".png")) == sorted(set(page.refs))
    assert page.anchors and set(page.anchors) <= page.ids  # in-page links land somewhere


def test_results_table_equals_fixture_rows(built):
    fx, index = built
    page = parse(index)
    assert len(page.rows) == len(fx["rows"])
    for i, want in enumerate(fx["rows"]):
        got = page.rows[f"row-{i + 1}"]
        a = got["attrs"]
        assert (a["data-config"], a["data-kind"], a["data-method"], a["data-budget"]) == \
               (want["config_id"], want["kind"], want["method"], str(want["budget"]))
        for k in NUM_FIELDS:
            assert float(got["cells"][k]) == want[k], (i, k)
        assert float(got["cells"]["ratio"]) == pytest.approx(want["rel_rms"] / want["noise_floor"], rel=1e-12)
        assert a["data-flag"] == ("resolved" if want["resolved"] else "unresolved"), i
        lo, hi = got["interval"]
        assert float(lo) == want["error_lo"] and (hi == "" if want["error_hi"] is None else float(hi) == want["error_hi"])
    # The fixture has resolved and unresolved rows, an unbounded interval among them.
    assert {r["resolved"] for r in fx["rows"]} == {True, False}
    assert any(r["error_hi"] is None for r in fx["rows"])


class Ranking(HTMLParser):
    """The summary's ranking items: (kind, config, methods in order, text)."""

    def __init__(self):
        super().__init__()
        self.items, self._cur = [], None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "li" and "data-ranking" in a:
            self._cur = [a["data-kind"], a["data-config"], a["data-ranking"].split(","), ""]
            self.items.append(self._cur)

    def handle_endtag(self, tag):
        if tag == "li":
            self._cur = None

    def handle_data(self, data):
        if self._cur is not None:
            self._cur[3] += data


def test_summary_ranks_methods_by_error_at_the_largest_budget(built):
    fx, index = built
    p = Ranking()
    p.feed(open(index, encoding="utf-8").read())
    best = {}
    for r in fx["rows"]:
        k = (r["kind"], r["config_id"], r["method"])
        if k not in best or r["budget"] > best[k]["budget"]:
            best[k] = r
    want = {}
    for (kind, cid, m), r in best.items():
        want.setdefault((kind, cid), []).append(r)
    assert sorted((k, c) for k, c, _, _ in p.items) == sorted(want)
    for kind, cid, methods, text in p.items:
        ranked = sorted(want[(kind, cid)], key=lambda r: r["error"])
        assert methods == [r["method"] for r in ranked]
        # "<" exactly where two neighbours' intervals are disjoint, "≈" where they overlap.
        apart = [a["error_hi"] is not None and a["error_hi"] < b["error_lo"] for a, b in zip(ranked, ranked[1:])]
        assert text.count(" < ") == sum(apart) and text.count(" ≈ ") == len(apart) - sum(apart), text
        for r in ranked:
            assert f"{r['method']} {fmt_interval(r['error'], r['error_lo'], r['error_hi'])}" in text
            assert (f"{fmt_interval(r['error'], r['error_lo'], r['error_hi'])} (not resolved)" in text) == \
                   (not r["resolved"])
    assert any(" ≈ " in t for *_, t in p.items) and any(" < " in t for *_, t in p.items)


def test_provenance_on_the_page(built):
    fx, index = built
    text = open(index, encoding="utf-8").read()
    prov = json.load(open(os.path.join(fx["folder"], "provenance.json")))
    assert prov["command"] in text and prov["code_version"] in text
    for r in fx["rows"]:
        assert r["output"] in text and r["reference"] in text  # every EXR with its metadata, every reference


def test_not_paper_sweep_has_no_paper_table(built):
    _, index = built
    page = parse(index)
    assert page.paper == []
    assert "Not shown" in open(index, encoding="utf-8").read()


def test_paper_table_equals_measured_and_states_verdicts(built_paper):
    fx, res, out = built_paper
    index = res.stdout.strip().splitlines()[-1]
    assert index == os.path.join(out, "index.html") and os.path.isfile(index)
    page = parse(index)
    # The paper configuration is sigma_t = 1, albedo 0.95: config c01; each method at its largest budget.
    best = {}
    for r in fx["rows"]:
        if r["params"]["medium.albedo"] == 0.95:
            k = (r["kind"], r["method"])
            if k not in best or r["budget"] > best[k]["budget"]:
                best[k] = r
    assert len(page.paper) == len(PUBLISHED)
    text = open(index, encoding="utf-8").read()
    for line in page.paper:
        k = (line["attrs"]["data-kind"], line["attrs"]["data-method"])
        b = best[k]
        assert float(line["cells"]["published"]) == PUBLISHED[k]
        assert float(line["cells"]["measured"]) == b["error"]  # the headline error, not rel_rms
        assert float(line["cells"]["rel_rms"]) == b["rel_rms"]
        matched = abs(b["error"] - PUBLISHED[k]) <= MATCH_TOL
        what = "Ψ" if k[0] == "psi" else "image"
        sentence = (f"{what} RMS of {k[1]}: measured {b['error']:.3f} (95% interval "
                    f"{fmt_interval(b['error'], b['error_lo'], b['error_hi'])}), paper {PUBLISHED[k]:.2f}: "
                    + ("matches" if matched else "does not match"))
        assert sentence in text
        assert ("NOT resolved" in sentence_after(text, sentence)) == (not b["resolved"]), k
    assert not best[("psi", "single")]["resolved"]  # WIDE: so the verdict's "NOT resolved" is exercised
    order = best[("psi", "proposed")]["error"] < best[("psi", "direct")]["error"] < best[("psi", "single")]["error"]
    assert ("proposed &lt; direct &lt; single, " + ("holds" if order else "does NOT hold")) in text


def sentence_after(text: str, start: str) -> str:
    i = text.index(start)
    return text[i:text.index("</li>", i)]


def test_csv_is_read_when_json_is_absent(compare_folder, tmp_path):
    folder = str(tmp_path / "out")
    shutil.copytree(compare_folder["folder"], folder)
    os.remove(os.path.join(folder, "results.json"))
    ds = load(folder)
    assert ds.source == "results.csv" and len(ds.rows) == len(compare_folder["rows"])
    for got, want in zip(ds.rows, compare_folder["rows"]):
        assert got.params == want["params"] and got.above_noise == want["above_noise"]
        for k in NUM_FIELDS + NEW_FIELDS:
            v = getattr(got, k) if hasattr(got, k) else float(got.extra[k])
            assert v == want[k] and type(v) is type(want[k]), k


def _broken(compare_folder, tmp_path, how):
    folder = str(tmp_path / "out")
    shutil.copytree(compare_folder["folder"], folder)
    row = compare_folder["rows"][5]
    if how == "missing exr":
        os.remove(os.path.join(folder, row["output"]))
        return folder, row["output"], "missing"
    if how == "corrupt exr":
        p = os.path.join(folder, row["reference_output"])
        data = open(p, "rb").read()
        open(p, "wb").write(data[: len(data) // 2])
        return folder, row["reference_output"], "corrupt"
    if how == "empty table":
        for f in ("results.json", "results.csv"):
            os.remove(os.path.join(folder, f))
        json.dump({"columns": [], "rows": []}, open(os.path.join(folder, "results.json"), "w"))
        return folder, "results.json", "empty"
    if how == "missing new field":
        t = json.load(open(os.path.join(folder, "results.json")))
        del t["rows"][2]["resolved"]
        json.dump(t, open(os.path.join(folder, "results.json"), "w"))
        return folder, "row 3", "resolved"
    if how == "missing field":
        t = json.load(open(os.path.join(folder, "results.json")))
        del t["rows"][3]["noise_floor"]
        json.dump(t, open(os.path.join(folder, "results.json"), "w"))
        return folder, "row 4", "noise_floor"
    raise AssertionError(how)


@pytest.mark.parametrize("how", ["missing exr", "corrupt exr", "empty table", "missing field", "missing new field"])
def test_bad_input_gives_one_clear_line(compare_folder, tmp_path, how):
    folder, names, says = _broken(compare_folder, tmp_path, how)
    res = run_cli(folder)
    assert res.returncode == 2, res.stdout + res.stderr
    assert "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("reports: "), res.stderr
    assert names in lines[0] and says in lines[0], lines[0]
    assert not os.path.exists(os.path.join(folder, "report", "index.html"))


def test_signed_error_map_carries_the_tables_rms(compare_folder):
    """mean(e^2) of the drawn error map over the scored region equals rel_rms^2 (up to the region's share of ||ref||)."""
    from reports.exr import read_exr
    from reports.maps import signed_error

    import numpy as np

    for r in compare_folder["rows"][:6] + compare_folder["rows"][-6:]:
        ch = "psi" if r["kind"] == "psi" else "medium"
        x = read_exr(os.path.join(compare_folder["folder"], r["output"])).channel(ch)
        ref = read_exr(os.path.join(compare_folder["folder"], r["reference_output"])).channel(ch)
        mask = np.ones(ref.shape, bool)
        if r["kind"] == "psi":
            mask[:, 0] = False
        e = signed_error(x, ref)
        # e = (x - ref) / rms(ref over all), so over the region: ||x - ref||_R / ||ref||_R = ||e||_R / ||ref/rms||_R.
        got = np.linalg.norm(e[mask]) / np.linalg.norm((ref / np.sqrt(np.mean(ref ** 2)))[mask])
        assert got == pytest.approx(r["rel_rms"], rel=1e-5)  # float32 EXR round trip


def test_paper_sweep_without_the_paper_medium_says_so(tmp_path):
    fx = make_folder(str(tmp_path / "out"), name="paper-variant", sigma_s_values=(0.5,))
    from reports.paper import compare as paper_compare

    res = paper_compare(load(fx["folder"]))
    assert res.applies and res.lines == []
    assert "No configuration of this sweep has sigma_t = 1, sigma_s = 0.95" in res.statements[0]


def test_verdicts_come_from_resolved_not_above_noise(compare_folder, tmp_path):
    """Flipping above_noise changes nothing the report says; resolved decides the flag; an error outside its own
    interval and a "resolved" unbounded interval are reported."""
    from reports.builder import Report, _check_consistency

    folder = str(tmp_path / "out")
    shutil.copytree(compare_folder["folder"], folder)
    t = json.load(open(os.path.join(folder, "results.json")))
    for r in t["rows"]:
        r["above_noise"] = not r["above_noise"]
    t["rows"][2]["error_lo"] = t["rows"][2]["error"] * 1.1     # the error outside its interval
    t["rows"][3]["error_hi"], t["rows"][3]["resolved"] = None, True
    assert t["rows"][5]["resolved"]
    t["rows"][5]["resolved"] = False                              # against the rule and its narrow interval
    json.dump(t, open(os.path.join(folder, "results.json"), "w"))
    rep = Report(ds=load(folder), out_dir=str(tmp_path / "r"), exrs={})
    _check_consistency(rep)
    assert [n.split(" (")[0] for n in rep.notes] == ["row 3", "row 4", "row 6"], rep.notes
    assert "outside its own interval" in rep.notes[0] and "unbounded" in rep.notes[1]
    assert "resolved is false" in rep.notes[2] and "says true" in rep.notes[2]
    assert rep.flag(rep.ds.rows[5]) == "unresolved"  # the row's own word, noted but not overridden
    for got, want in zip(rep.ds.rows[6:], compare_folder["rows"][6:]):
        assert rep.flag(got) == ("resolved" if want["resolved"] else "unresolved")


def test_paper_table_flag_and_closest_reading(tmp_path):
    """"paper_table" in sweep.json decides over the name; with several readings the closest one is named."""
    from reports.paper import compare as paper_compare

    fx = make_folder(str(tmp_path / "out"), name="paper", sigma_s_values=(0.95, 0.5))
    ds = load(fx["folder"])
    ds.sweep["paper_table"] = False
    assert not paper_compare(ds).applies
    ds.sweep["paper_table"] = True
    # Two readings of the paper's setup: make the second configuration the paper medium too.
    second = ds.config_ids()[1]
    ds.scenes[second]["medium"]["albedo"] = 0.95
    for r in ds.rows:
        if r.config_id == second:
            r.params = {"medium.albedo": 0.95, "phase.width_definition": "hwhm"}
    res = paper_compare(ds)
    assert res.applies and len(res.lines) == 2 * len(PUBLISHED)
    dist = {}
    for ln in res.lines:
        dist.setdefault(ln.config_id, []).append(abs(ln.measured - ln.published))
    best = min(dist, key=lambda c: sum(dist[c]))
    assert f"{best} (medium.albedo=" in res.statements[-1] and "comes closest" in res.statements[-1]
    other = next(c for c in dist if c != best)
    assert f"(the others: {other} {sum(dist[other]) / len(PUBLISHED):.3f})" in res.statements[-1]
