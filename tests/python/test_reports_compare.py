"""The report on a folder written by the real compare tool (end to end through the contract).

Runs only when the build tree is known (BS_BUILD_DIR, set by ctest) and holds
compare with the narrow-beam methods and the path tracer linked; a tiny
image-only sweep keeps it to a few seconds.
"""
from __future__ import annotations

import json
import os
import subprocess

import pytest

from conftest import ROOT
from test_reports import NUM_FIELDS, parse

import reports

SCENE = {
    "name": "tiny beam", "medium": {"sigma_t": 1.0, "albedo": 0.95}, "phase": {"type": "gaussian", "B": 0.05},
    "beams": [{"position": [-4, 0, 0], "direction": [1, 0, 0], "B_l": 0.005, "power": 1.0}],
    "camera": {"position": [0, 0, 8], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_deg": 60, "width": 24, "height": 16},
    "psi": {"beam": 0, "z_max": 8, "nz": 16, "r_max": 1.6, "nr": 8},
}


def compare_binary():
    build = os.environ.get("BS_BUILD_DIR")
    exe = os.path.join(build, "compare", "compare") if build else ""
    if not exe or not os.path.isfile(exe):
        pytest.skip("compare not built (BS_BUILD_DIR unset or without compare/compare)")
    return exe


def test_report_of_a_real_compare_run(tmp_path):
    exe = compare_binary()
    with open(tmp_path / "scene.json", "w") as f:
        json.dump(SCENE, f)
    sweep = {"name": "tiny", "scene": "scene.json", "kinds": ["image"],
             "axes": [{"field": "medium.albedo", "values": [0.8, 0.95]}],
             "methods": [{"name": "proposed", "budgets": [8, 32]}, {"name": "single", "budgets": [8]},
                         {"name": "pathtracer", "budgets": [1, 2]}],
             "reference": {"image": {"budget": 4, "seed": 1}}}
    with open(tmp_path / "sweep.json", "w") as f:
        json.dump(sweep, f)
    out = tmp_path / "out"
    run = subprocess.run([exe, "run", str(tmp_path / "sweep.json"), "--out", str(out), "--cache", str(tmp_path / "cache"),
                          "--threads", "2", "--quiet"], capture_output=True, text=True, timeout=300)
    if run.returncode != 0 and "does not exist for kind" in run.stderr:
        pytest.skip("compare built without the methods: " + run.stderr.strip().splitlines()[-1])
    assert run.returncode == 0, run.stderr
    index = reports.build(str(out), str(tmp_path / "report"))
    page = parse(index)
    rows = json.load(open(out / "results.json"))["rows"]
    assert rows and len(page.rows) == len(rows)
    for i, want in enumerate(rows):
        got = page.rows[f"row-{i + 1}"]
        assert got["attrs"]["data-method"] == want["method"]
        # The verdict is the row's resolved (null error: a broken output), never above_noise.
        assert got["attrs"]["data-flag"] == ("broken" if want["error"] is None else
                                             "resolved" if want["resolved"] else "unresolved"), i
        for k in NUM_FIELDS:
            v = got["cells"][k]
            assert (v == "" and want.get(k) is None) or float(v) == want[k], (i, k)
    for ref in page.refs:
        assert os.path.isfile(os.path.join(os.path.dirname(index), ref)), ref
    assert {"time_image.png", "param_image_medium.albedo.png"} <= set(page.refs)
    assert sum(r.startswith("map_image_") for r in page.refs) == 2
    assert json.load(open(out / "provenance.json"))["command"].split(" ")[0] == exe
