"""The Python module beamshaft (python/): the same numbers as the tools.

For every method on a small scene, the module's arrays are bit-identical to
the EXR the command-line tool writes at the same seed and budget (the module
calls the same bs::Method code; a difference means the two paths diverged).
Scene errors arrive as InputError with the C++ parser's message (checked
against bs_scene's own line), overrides reach the parser, EXRs round-trip
(checked with the independent OpenEXR reader too), Ctrl-C stops a run with
its partial result, progress reaches a callback, and the metrics agree with
their formulas computed here in numpy.

The module is imported from BS_BUILD_DIR/python, where the normal CMake build
puts it when nanobind is in the venv; without it the tests are skipped."""
import json
import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

from conftest_tools import BUILD, REPO, need

sys.path.insert(0, str(BUILD / "python"))
bs = pytest.importorskip("beamshaft", reason="beamshaft module not built in BS_BUILD_DIR/python")

SCENE_FILE = REPO / "scenes" / "paper_like.json"
SMALL = ["camera.width=20", "camera.height=14", "psi.nz=10", "psi.nr=8", "narrowbeam.axis_samples=256",
         "narrowbeam.steps=32"]
SEED = 3
# (kind, method, budget, the tool's argv after the scene)
CASES = [
    ("image", "pathtracer", 2, lambda n: ["pathtracer", "--spp", str(n)]),
    ("psi", "photon_count", 20000, lambda n: ["photon_count", "--photons", str(n)]),
    ("psi", "single", 0, lambda n: ["narrowbeam", "psi", "--model", "single"]),
    ("psi", "direct", 0, lambda n: ["narrowbeam", "psi", "--model", "direct"]),
    ("psi", "proposed", 0, lambda n: ["narrowbeam", "psi", "--model", "proposed"]),
    ("image", "single", 0, lambda n: ["narrowbeam", "render", "--method", "single", "--png", "none"]),
    ("image", "direct", 0, lambda n: ["narrowbeam", "render", "--method", "direct", "--png", "none"]),
    ("image", "proposed", 16, lambda n: ["narrowbeam", "render", "--method", "proposed", "--png", "none",
                                         "--samples", str(n)]),
]


def tool_output(tmp_path, argv, name):
    exe = need(argv[0].split()[0])
    sets = [a for s in SMALL for a in ("--set", s)]
    out = tmp_path / f"{name}.exr"
    cmd = [exe, *argv[1:2]] if argv[0] == "narrowbeam" else [exe]
    rest = argv[2:] if argv[0] == "narrowbeam" else argv[1:]
    r = subprocess.run([*cmd, str(SCENE_FILE), *rest, *sets, "--seed", str(SEED), "--threads", "2", "--quiet",
                        "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return bs.read_exr(out)


@pytest.mark.parametrize("kind,method,budget,argv", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_module_equals_tool_bit_for_bit(tmp_path, kind, method, budget, argv):
    scene = bs.load_scene(SCENE_FILE, set=SMALL)
    got = bs.run(scene, method, kind=kind, seed=SEED, samples=budget, threads=1, progress=False)
    want = tool_output(tmp_path, argv(budget), f"{kind}-{method}")
    value = "psi" if kind == "psi" else "medium"
    assert value in got.channels
    # The tool adds resume state of its own (photon_count); everything the module returns is in the file.
    assert set(got.channels) <= set(want.channels), set(got.channels) - set(want.channels)
    for name, a in got.channels.items():
        b = want[name]
        assert a.dtype == np.float32 and a.shape == b.shape, name
        assert np.array_equal(a.view(np.uint32), b.view(np.uint32)), f"channel {name} differs from the tool's"
    assert got.meta["samples"] == want.meta["samples"]
    assert got.meta["scene"] == want.meta["scene"]
    assert not got.interrupted


def test_thread_count_does_not_change_the_numbers():
    scene = bs.load_scene(SCENE_FILE, set=SMALL)
    a = bs.run(scene, "photon_count", seed=5, samples=20000, threads=1, progress=False)
    b = bs.run(scene, "photon_count", seed=5, samples=20000, threads=2, progress=False)
    assert np.array_equal(a["psi"].view(np.uint32), b["psi"].view(np.uint32))


def test_scene_errors_carry_the_parsers_message(tmp_path):
    bad = json.loads(SCENE_FILE.read_text())
    bad["medium"]["albedo"] = 1.5
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    r = subprocess.run([need("bs_scene"), str(path)], capture_output=True, text=True)
    assert r.returncode == 2
    cli_message = r.stderr.strip().split("error: ", 1)[1]
    with pytest.raises(bs.InputError) as e:
        bs.load_scene(path)
    assert str(e.value) == cli_message
    assert isinstance(e.value, ValueError)
    with pytest.raises(bs.InputError, match="albedo"):
        bs.load_scene(bad)  # the same refusal from a dict
    no_camera = json.loads(SCENE_FILE.read_text())
    del no_camera["camera"]
    with pytest.raises(bs.InputError, match="camera"):
        bs.run(no_camera, "pathtracer", progress=False)  # an image method refuses before any work


def test_overrides_reach_the_parser():
    scene = bs.load_scene(SCENE_FILE, set=["medium.albedo=0.5", "camera.width=8"])
    eff = scene.effective
    assert eff["medium"]["albedo"] == 0.5 and eff["camera"]["width"] == 8
    assert eff["medium"]["sigma_t"] == 1.0  # albedo keeps sigma_t (core/scene/scene.h)
    from_dict = bs.load_scene(json.loads(SCENE_FILE.read_text()), set=["medium.albedo=0.5", "camera.width=8"])
    assert from_dict.effective == eff
    assert scene.with_overrides(["camera.width=4"]).effective["camera"]["width"] == 4
    with pytest.raises(bs.InputError, match="nosuchfield"):
        bs.load_scene(SCENE_FILE, set=["medium.nosuchfield=1"])
    with pytest.raises(bs.InputError):
        bs.load_scene(SCENE_FILE, set=["medium.albedo"])  # no '='


def test_psi_model_budget_is_the_axis_samples():
    scene = bs.load_scene(SCENE_FILE, set=SMALL)
    r = bs.run(scene, "single", kind="psi", samples=128, progress=False)
    assert json.loads(r.meta["scene"])["narrowbeam"]["axis_samples"] == 128
    assert r.meta["axis_samples"] == "128"


def test_exr_round_trip(tmp_path):
    rng = np.random.default_rng(7)
    channels = {"medium": rng.random((5, 7), dtype=np.float32), "medium.var": rng.random((5, 7)).astype(np.float32)}
    channels["medium"][0, 0] = np.float32(1e-38)
    path = tmp_path / "x.exr"
    bs.write_exr(path, channels, meta={"method": "test", "note": "a b"})
    back = bs.read_exr(path)
    assert list(back.channels) == list(channels)
    for n in channels:
        assert np.array_equal(back[n].view(np.uint32), channels[n].view(np.uint32))
    assert back.meta["method"] == "test" and back.meta["note"] == "a b"
    bs.write_exr(tmp_path / "y.exr", back)  # an Output writes as it was read
    assert bs.read_exr(tmp_path / "y.exr").meta == back.meta
    OpenEXR = pytest.importorskip("OpenEXR")
    f = OpenEXR.InputFile(str(path))
    raw = np.frombuffer(f.channel("medium"), dtype=np.float32).reshape(5, 7)
    assert np.array_equal(raw, channels["medium"])
    with pytest.raises(bs.InputError):
        bs.read_exr(tmp_path / "missing.exr")
    with pytest.raises(bs.InputError):
        bs.write_exr(tmp_path / "z.exr", {"a": np.zeros(3)})


def test_ctrl_c_returns_the_partial_result():
    scene = bs.load_scene(SCENE_FILE, set=SMALL)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(bs.Interrupted) as e:
            bs.run(scene, "photon_count", samples=10**10, threads=2, progress=False)
    finally:
        timer.cancel()
    r = e.value.result
    assert r.interrupted and 0 <= r.samples < 10**10
    assert r.meta["interrupted"] == "true" and int(r.meta["samples"]) == r.samples
    assert isinstance(e.value, KeyboardInterrupt)
    # The flag is cleared: the next run is whole.
    again = bs.run(scene, "photon_count", samples=20000, progress=False)
    assert not again.interrupted and again.samples == 20000


def test_progress_reaches_a_callback():
    lines = []
    bs.run(bs.load_scene(SCENE_FILE, set=SMALL), "photon_count", samples=20000, progress=lines.append)
    assert lines and any("20000/20000" in ln for ln in lines), lines


def test_metrics_match_their_formulas():
    rng = np.random.default_rng(11)
    ref = (1 + rng.random((12, 9))).astype(np.float32)
    x = (ref * (1 + 0.1 * rng.standard_normal(ref.shape))).astype(np.float32)
    row = bs.metrics(x, ref)
    d, r = x.astype(np.float64) - ref, ref.astype(np.float64)
    assert row["rel_rms"] == pytest.approx(np.sqrt((d ** 2).sum() / (r ** 2).sum()), rel=1e-9)
    eps = 1e-2 * np.abs(r).max()
    assert row["rel_mse"] == pytest.approx(np.mean(d ** 2 / (r ** 2 + eps ** 2)), rel=1e-9)
    assert row["max_rel"] == pytest.approx(np.max(np.abs(d) / np.maximum(np.abs(r), eps)), rel=1e-6)
    assert row["elements"] == ref.size
    # Psi: bins within psi_axis_radius of the axis are left out (compare/metrics.h).
    row = bs.metrics(x, ref, kind="psi", psi_dr=0.05)
    assert row["elements"] == 12 * (9 - 2)


def test_score_of_a_run_against_a_reference():
    scene = bs.load_scene(SCENE_FILE, set=SMALL)
    ref = bs.run(scene, "pathtracer", samples=2, progress=False)
    img = bs.run(scene, "proposed", kind="image", progress=False)
    row, maps = bs.score(img, ref, maps=True)
    assert row["kind"] == "image" and row["elements"] == 20 * 14
    assert np.allclose(maps["error"], img["medium"] - ref["medium"])
    with pytest.raises(bs.InputError, match="kind"):
        bs.run(scene, "proposed", progress=False)  # exists for image and psi
