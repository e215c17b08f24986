"""Faults (issue 8): kill -9 a real long `pathtracer` run and a real `compare
run` at a random (seeded) moment. The outputs the process had finished must be
intact and valid, no truncated file may remain under a final name (only the
atomic writer's "<name>.tmp-<pid>-<random>" temporaries may be partial), and a
rerun completes; for compare, cache entries finished before the kill are
reused, not recomputed (same inode and mtime: core/util/fileio's atomic rename would
replace both).

Issue 16: a full disk (a small tmpfs, mounted here when the test may; skipped
otherwise) makes every tool exit non-zero with its old outputs intact and no
temporary left, also when the image fits OpenEXR's write buffer (that once
gave exit 0 and a 0-byte file) and when only the first of several outputs fits
(psi and photon_count replaced their first outputs before failing on a later
one: all of a run's outputs are now written and verified before any is
renamed)."""
import json
import os
import pathlib
import random
import signal
import subprocess
import time
import uuid

import pytest

from conftest_tools import need

OpenEXR = pytest.importorskip("OpenEXR")

RNG = random.Random(8)  # the "random moment", reproducible

SCENE = {
    "medium": {"sigma_t": 1.0, "albedo": 0.9}, "phase": {"type": "gaussian", "B": 0.05},
    "beams": [{"position": [-4, 0, 0], "direction": [1, 0, 0], "B_l": 0.005, "power": 1.0}],
    "camera": {"position": [0, 0, 8], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_deg": 60, "width": 24, "height": 16},
    "psi": {"beam": 0, "z_max": 8, "nz": 16, "r_max": 1.6, "nr": 8},
}


def exr_meta(path):
    """Header of a complete EXR (raises / fails on a truncated one)."""
    f = OpenEXR.InputFile(str(path))
    assert f.isComplete(), f"{path}: truncated EXR under a final name"
    h = f.header()
    for c in h["channels"]:
        f.channel(c)  # every channel decodes
    f.close()
    return {k: (v.decode() if isinstance(v, bytes) else v) for k, v in h.items()}


def final_files(folder):
    return [p for p in pathlib.Path(folder).rglob("*") if p.is_file() and ".tmp-" not in p.name]


def start(argv, cwd):
    return subprocess.Popen(argv, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)


def kill9(proc):
    os.killpg(proc.pid, signal.SIGKILL)  # its own session: only this run's processes
    proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL, "the run ended before the kill; make it longer"


def test_kill9_pathtracer_checkpoints_survive_and_resume(tmp_path):
    exe = need("pathtracer")
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    out = tmp_path / "out.exr"
    argv = [exe, "scene.json", "--out", str(out), "--spp", "1000000", "--checkpoint", "0.2", "--threads", "1", "--quiet"]
    p = start(argv, tmp_path)
    # Wait for the first checkpoint, then kill at a random moment after it.
    t0 = time.time()
    while not out.exists() and time.time() - t0 < 60 and p.poll() is None:
        time.sleep(0.02)
    assert out.exists(), "no checkpoint written within 60 s"
    time.sleep(RNG.uniform(0.0, 1.5))
    kill9(p)
    for f in final_files(tmp_path):
        if f.suffix == ".exr":
            exr_meta(f)
    meta = exr_meta(out)
    done = int(meta["beamshaft:samples"])
    assert done >= 1
    # Rerun: continue the checkpoint to a few passes more; it completes and counts on.
    want = done + 3
    r = subprocess.run([exe, "scene.json", "--out", str(out), "--resume", str(out), "--spp", str(want),
                        "--threads", "1", "--quiet"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert int(exr_meta(out)["beamshaft:samples"]) == want


def test_kill9_compare_run_keeps_finished_cache_entries(tmp_path):
    exe = need("compare")
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    sweep = {"name": "faults", "scene": "scene.json", "kinds": ["image"],
             "axes": [{"field": "medium.albedo", "values": [0.5, 0.6, 0.7, 0.8, 0.9]}],
             "methods": [{"name": "proposed", "budgets": [8, 16]}, {"name": "pathtracer", "budgets": [64, 256]}],
             "reference": {"image": {"budget": 256, "seed": 1}}}
    (tmp_path / "sweep.json").write_text(json.dumps(sweep))
    cache, out = tmp_path / "cache", tmp_path / "out"
    argv = [exe, "run", "sweep.json", "--out", str(out), "--cache", str(cache), "--threads", "1", "--jobs", "1", "--quiet"]
    p = start(argv, tmp_path)
    t0 = time.time()
    while time.time() - t0 < 120 and p.poll() is None and not list(cache.glob("*.exr")):
        time.sleep(0.01)
    if p.poll() is not None:
        err = p.stderr.read().decode()
        if "does not exist for kind" in err:
            pytest.skip("compare built without the methods")
        pytest.fail(f"compare ended before the kill (rc {p.returncode}): {err}")
    time.sleep(RNG.uniform(0.0, 0.5))
    kill9(p)
    finished = {}
    for f in final_files(cache):
        if f.suffix == ".exr":
            exr_meta(f)  # complete and decodable
            st = f.stat()
            finished[f.name] = (st.st_ino, st.st_mtime_ns)
    assert finished, "no cache entry had finished"
    r = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert not list(cache.glob("*.bad")), "a cache entry left by the kill was corrupt"
    for name, ident in finished.items():
        st = (cache / name).stat()
        assert (st.st_ino, st.st_mtime_ns) == ident, f"{name} was recomputed"
    assert len(list(cache.glob("*.exr"))) > len(finished)
    rows = json.loads((out / "results.json").read_text())["rows"]
    assert rows
    for f in final_files(tmp_path):
        if f.suffix == ".exr":
            exr_meta(f)


# --- full disk (issue 16 item 6) --------------------------------------------------

PAGE = 4096

# tool label -> argv after the binary (before the scene), options, the outputs' suffixes in write order
FULL_DISK_TOOLS = {
    "narrowbeam psi": (["narrowbeam", "psi"], ["--model", "proposed"], [".exr", ".json", ".csv"]),
    "photon_count": (["photon_count"], ["--photons", "2000", "--threads", "1"], [".exr", ".json", ".csv"]),
    "pathtracer": (["pathtracer"], ["--spp", "1", "--threads", "1", "--checkpoint", "0"], [".exr", ".png"]),
    "narrowbeam render": (["narrowbeam", "render"], ["--method", "single"], [".exr", ".png"]),
}


@pytest.fixture
def small_disk(tmp_path):
    """A 1 MiB tmpfs on tmp_path/disk (root only); unmounted afterwards."""
    disk = tmp_path / "disk"
    disk.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m,mode=0755", "tmpfs", str(disk)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs for a full disk (needs root): {r.stderr.strip()}")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)


def fill(disk, room):
    """Fills the disk, then frees `room` bytes (whole pages)."""
    filler = disk / f"filler-{uuid.uuid4().hex}"
    with open(filler, "wb", buffering=0) as f:
        try:
            while True:
                f.write(b"x" * PAGE)
        except OSError:
            pass
    size = filler.stat().st_size
    os.truncate(filler, max(0, size - room))


@pytest.mark.parametrize("room", ["none", "first output"])
@pytest.mark.parametrize("label", list(FULL_DISK_TOOLS))
def test_full_disk_keeps_old_outputs(tmp_path, small_disk, label, room):
    prefix, opts, suffixes = FULL_DISK_TOOLS[label]
    exe = need(prefix[0])
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(SCENE))
    argv = [exe] + prefix[1:] + [str(scene)] + opts + ["--quiet"]
    # The new outputs' sizes, from a run on the ordinary disk.
    ref = tmp_path / "ref"
    ref.mkdir()
    r = subprocess.run(argv + ["--out", str(ref / "out.exr")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    first = (ref / ("out" + suffixes[0])).stat().st_size
    # Old outputs on the small disk, then no room, or room for the first new output only.
    old = {sfx: f"precious {sfx} from an earlier run".encode() for sfx in suffixes}
    for sfx, data in old.items():
        (small_disk / ("out" + sfx)).write_bytes(data)
    fill(small_disk, 0 if room == "none" else -(-first // PAGE) * PAGE)
    p = subprocess.run(argv + ["--out", str(small_disk / "out.exr")], capture_output=True, text=True, timeout=300)
    assert p.returncode != 0, f"{label}: exit 0 on a full disk"
    for sfx, data in old.items():
        assert (small_disk / ("out" + sfx)).read_bytes() == data, f"{label}: out{sfx} was replaced on a full disk"
    leftovers = [f.name for f in small_disk.iterdir() if ".tmp-" in f.name]
    assert not leftovers, f"temporaries left on the full disk: {leftovers}"
    assert "No space left" in p.stderr, p.stderr  # the reason, in the one line
