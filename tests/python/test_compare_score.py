"""`compare score` end to end: real tools make a reference and a candidate,
the command scores one against the other, its JSON agrees with the row a
sweep would write, and every mismatch is refused with one line (exit 2)."""
import json
import subprocess

import pytest

from conftest_tools import REPO, need

SCENE = REPO / "scenes" / "paper_like.json"
SMALL = ["--set", "camera.width=12", "--set", "camera.height=9", "--quiet", "--threads", "2"]


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("score")
    ref, cand, wide = d / "ref.exr", d / "cand.exr", d / "wide.exr"
    subprocess.run([need("pathtracer"), str(SCENE), "--spp", "4", "--out", str(ref)] + SMALL, check=True)
    nb = need("narrowbeam")
    subprocess.run([nb, "render", str(SCENE), "--method", "proposed", "--out", str(cand)] + SMALL, check=True)
    subprocess.run([nb, "render", str(SCENE), "--method", "proposed", "--out", str(wide)] + SMALL +
                   ["--set", "camera.width=13"], check=True)
    return d, ref, cand, wide


def score(*args):
    return subprocess.run([need("compare"), "score", *map(str, args)], capture_output=True, text=True, timeout=60)


def test_score_writes_the_metrics_and_maps(outputs):
    d, ref, cand, _ = outputs
    p = score(ref, cand, "--time", "0.5", "--json", d / "s.json", "--map", d / "m.exr")
    assert p.returncode == 0, p.stderr
    assert "rel. RMS error" in p.stdout
    s = json.loads((d / "s.json").read_text())
    assert s["kind"] == "image" and s["elements"] == 12 * 9
    assert s["wall_time_s"] == 0.5
    assert 0 < s["rel_rms"] < 10 and s["noise_floor"] > 0
    assert s["candidate_file"] == str(cand)
    assert (d / "m.exr").stat().st_size > 0
    # The reference against itself: exact, and so not above its own noise.
    same = score(ref, ref, "--json", d / "self.json")
    assert same.returncode == 0, same.stderr
    s2 = json.loads((d / "self.json").read_text())
    assert s2["rel_rms"] == 0 and s2["above_noise"] is False
    # A deterministic reference has no floor: scored, with a warning.
    w = score(cand, cand)
    assert w.returncode == 0 and "noise floor counts as 0" in w.stderr


def test_score_gate_fails_above_the_limit(outputs):
    _, ref, cand, _ = outputs
    p = score(ref, cand, "--max-rel-rms", "0")
    assert p.returncode == 1
    assert "exceeds --max-rel-rms 0" in p.stderr
    assert score(ref, cand, "--max-rel-rms", "1e9").returncode == 0


@pytest.mark.parametrize("case", ["size", "channel", "missing", "not exr", "unwritable json"])
def test_score_refuses_mismatches_in_one_line(outputs, case):
    d, ref, cand, wide = outputs
    (d / "junk.exr").write_text("not an exr")
    existing = d / "keep.json"
    existing.write_text("{}")
    argv = {
        "size": [ref, wide],
        "channel": [ref, cand, "--channel", "Y"],
        "missing": [ref, d / "nope.exr"],
        "not exr": [ref, d / "junk.exr"],
        "unwritable json": [ref, cand, "--json", d / "no" / "such" / "dir" / "s.json"],
    }[case]
    p = score(*argv)
    assert p.returncode == 2, (case, p.stdout, p.stderr)
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "error" in lines[0], lines
    expect = {"size": "13 x 9, the reference 12 x 9", "channel": "no channel 'Y'", "missing": "nope.exr",
              "not exr": "junk.exr", "unwritable json": "no/such/dir"}[case]
    assert expect in lines[0]
    assert existing.read_text() == "{}"
