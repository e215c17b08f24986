"""The tools' multi-part EXRs (core/util/image_exr.h) as Python reads them: the
OpenEXR bindings' InputFile (reports/exr.py, the photon_count resume test)
sees part 0 "image": every image channel and all metadata, none of the resume
state, and a "Y" equal to "medium" that reports.exr.read_exr drops, as the
C++ reader does. The state is read back by the tools themselves (--resume)."""
import json

import numpy as np
import pytest

from conftest_tools import need

OpenEXR = pytest.importorskip("OpenEXR")
Imath = pytest.importorskip("Imath")

SCENE = {
    "medium": {"sigma_t": 1.0, "albedo": 0.9},
    "phase": {"type": "henyey_greenstein", "g": 0.7},
    "beams": [{"position": [-1.5, 0, 0], "direction": [1, 0, 0], "B_l": 0.01, "power": 1.0}],
    "camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "width": 12, "height": 8, "fov_deg": 60},
    "psi": {"beam": 0, "z_max": 4, "nz": 6, "r_max": 1, "nr": 5},
}


def run(argv, cwd):
    import subprocess

    r = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return r


def part0(path):
    f = OpenEXR.InputFile(str(path))
    try:
        assert f.isComplete()
        h = f.header()
        dw = h["dataWindow"]
        w, hh = dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1
        ft = Imath.PixelType(Imath.PixelType.FLOAT)
        chans = {n: np.frombuffer(f.channel(n, ft), dtype=np.float32).reshape(hh, w) for n in h["channels"]}
    finally:
        f.close()
    return h, chans


@pytest.mark.parametrize("tool", ["pathtracer", "photon_count"])
def test_part0_has_the_image_and_metadata_not_the_state(tmp_path, tool):
    exe = need(tool)
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    budget = ["--spp", "2"] if tool == "pathtracer" else ["--photons", "20000"]
    run([exe, "scene.json", "--seed", "3", "--threads", "1", "--quiet", "--out", "out.exr", *budget], tmp_path)
    h, chans = part0(tmp_path / "out.exr")
    state_prefix = "pt.state." if tool == "pathtracer" else "pc.state."
    assert chans and not [c for c in chans if c.startswith(state_prefix)]
    assert h["beamshaft:seed"] in (b"3", "3")
    assert h["beamshaft:tool"] in (tool.encode(), tool)

    from reports.exr import read_exr

    x = read_exr(str(tmp_path / "out.exr"))
    assert set(x.channels) == set(chans) - {"Y"}
    assert x.meta["seed"] == "3"
    if tool == "pathtracer":
        # Y is the viewers' copy of medium, bit for bit, and only that.
        assert h["beamshaftLuminanceOf"] in (b"medium", "medium")
        assert np.array_equal(chans["Y"].view(np.uint32), chans["medium"].view(np.uint32))
        assert "Y" not in x.channels and "medium.var" in x.channels
        assert np.array_equal(x.channel("medium"), chans["medium"].astype(np.float64))
    else:
        assert "Y" not in chans and "psi" in x.channels

    # The state is in the file: --resume continues from it (the tool reads every part).
    more = ["--spp", "3"] if tool == "pathtracer" else ["--photons", "30000"]
    run([exe, "scene.json", "--seed", "3", "--threads", "1", "--quiet", "--resume", "out.exr", "--out", "more.exr",
         *more], tmp_path)
    h2, _ = part0(tmp_path / "more.exr")
    assert h2["beamshaft:samples"] in (more[1].encode(), more[1])
