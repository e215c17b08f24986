"""photon_count is interrupt-safe like the path tracer (issue 4): SIGTERM a real
`photon_count` run; it writes a valid EXR + JSON + CSV with its true photon
count (whole batches) and exits 130; `--resume` continues it on another thread
count to exactly the files one uninterrupted run writes; a resume file of
another scene is refused with one line and exit 2."""
import json
import os
import signal
import subprocess
import time

import pytest

from conftest_tools import need

OpenEXR = pytest.importorskip("OpenEXR")

# Long walks (albedo 0.99) so that the run is still going when the signal comes.
SCENE = {
    "medium": {"sigma_t": 1.0, "albedo": 0.99, "slab": {"z0": 0.0, "z1": 6.0}},
    "phase": {"type": "henyey_greenstein", "g": 0.7},
    "beams": [{"position": [0, 0, 0], "direction": [0, 0, 1], "B_l": 0.01, "power": 1.0}],
    "psi": {"beam": 0, "z_max": 6, "nz": 12, "r_max": 2, "nr": 8},
}
PHOTONS, BATCH = 1200000, 5000
CHANNELS = ["psi", "psi.var", "order1", "order4plus", "direct", "direct.var"]


def exr(path):
    """Header (beamshaft meta as str) and the raw bytes of some channels of a complete EXR."""
    f = OpenEXR.InputFile(str(path))
    assert f.isComplete(), f"{path}: truncated EXR"
    h = f.header()
    data = {c: f.channel(c) for c in CHANNELS}
    f.close()
    meta = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in h.items() if k.startswith("beamshaft:")}
    return meta, data


def run(argv, cwd):
    return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=600)


def test_sigterm_then_resume_equals_uninterrupted(tmp_path):
    exe = need("photon_count")
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    common = ["scene.json", "--photons", str(PHOTONS), "--batch", str(BATCH), "--seed", "7", "--quiet"]
    # Warm start (libraries in the page cache), so that the signal does not come
    # before the tool has installed its handler; a run killed that early (rc -15)
    # is retried with a longer wait.
    assert run([exe, "scene.json", "--dump-scene"], tmp_path).returncode == 0
    for wait in (1.0, 2.0, 3.0):
        p = subprocess.Popen([exe, *common, "--threads", "2", "--out", "cut.exr"], cwd=tmp_path,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        time.sleep(wait)
        assert p.poll() is None, "photon_count ended before the signal; make the run longer"
        os.killpg(p.pid, signal.SIGTERM)  # its own session: only this run
        p.wait(timeout=120)
        if p.returncode != -signal.SIGTERM:
            break
    assert p.returncode == 130, p.stderr.read().decode()

    meta, _ = exr(tmp_path / "cut.exr")
    cut = json.loads((tmp_path / "cut.json").read_text())
    done = cut["photons"]
    assert cut["interrupted"] is True
    assert 0 <= done < PHOTONS and done % BATCH == 0  # the true count: whole batches
    assert int(meta["beamshaft:samples"]) == done
    assert meta["beamshaft:interrupted"] == "true"
    assert abs(cut["totals"]["energy_balance_residual"]) < 1e-12
    assert len((tmp_path / "cut.csv").read_text().splitlines()) == 1 + SCENE["psi"]["nz"] + 1

    r = run([exe, *common, "--threads", "1", "--resume", "cut.exr", "--out", "resumed.exr"], tmp_path)
    assert r.returncode == 0, r.stderr
    r = run([exe, *common, "--threads", "2", "--out", "full.exr"], tmp_path)
    assert r.returncode == 0, r.stderr

    m_res, d_res = exr(tmp_path / "resumed.exr")
    m_full, d_full = exr(tmp_path / "full.exr")
    assert m_res["beamshaft:samples"] == m_full["beamshaft:samples"] == str(PHOTONS)
    for c in CHANNELS:
        assert d_res[c] == d_full[c], f"channel {c} differs after resume"
    for k in ("beamshaft:moments", "beamshaft:totals"):
        assert m_res[k] == m_full[k]
    assert (tmp_path / "resumed.csv").read_text() == (tmp_path / "full.csv").read_text()
    j_res, j_full = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("resumed", "full"))
    assert j_res["resumed_from"] == done
    for k in ("photons", "moments", "totals"):
        assert j_res[k] == j_full[k]

    # Another scene (an override) is refused before any work, in one line.
    r = run([exe, *common, "--set", "medium.albedo=0.9", "--resume", "cut.exr", "--out", "other.exr"], tmp_path)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "resume" in r.stderr
    assert not (tmp_path / "other.exr").exists()
