"""Mitsuba 3 as an outside method (examples/mitsuba/, docs/mitsuba.md) against beamshaft's path tracer.

The real check of the mapping: a tiny, optically thin scene, single
scattering, rendered by Mitsuba (volpath with the beam and phase plugins) and
by beamshaft's path tracer at fixed seeds, must agree pixel by pixel within
both variances: max |z| under the Bonferroni bound for the pixel count, and
the pooled z of the image sums, each at half the family-wise level. A wrong
beam profile, phase width, camera orientation or raster order moves many
pixels by many sigma (docs/mitsuba.md lists the negative controls); the test
checks its own power against the mirrored images. On failure the images and
the z map are written to the test's temporary folder, named in the message.

Also: the command line refuses unmappable scenes with status 2, writes the
channels and time the sweep needs, and gives bit-identical output for one and
two threads. Skipped when mitsuba is not importable or the path tracer is not built."""
import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from conftest_tools import REPO, need

mi = pytest.importorskip("mitsuba", reason="mitsuba not installed (pip install '.[mitsuba]')")

sys.path.insert(0, str(REPO / "examples" / "mitsuba"))
from reports.exr import read_exr, write_exr  # noqa: E402

METHOD = REPO / "examples" / "mitsuba" / "mitsuba_method.py"
# Thin (tau ~ 1 across the view), a wide beam entering from the left, its source out of view (a point light
# in view makes the per-sample variance unbounded near it), camera off-axis so no mirror symmetry hides errors.
SCENE = {
    "medium": {"sigma_t": 0.3, "albedo": 0.3},
    "phase": {"type": "gaussian", "B": 0.3},
    "beams": [{"position": [-6, -0.8, 0.3], "direction": [1, 0.25, -0.1], "B_l": 0.1, "power": 1.0}],
    "camera": {"position": [1, 0.7, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_deg": 50,
               "width": 8, "height": 6},
}
ALPHA = 0.01  # family-wise: half to the per-pixel maximum, half to the pooled sum


def _z_crit(alpha_two_sided: float) -> float:
    """The standard normal quantile z with P(|Z| > z) = alpha (bisection on erfc)."""
    lo, hi = 0.0, 40.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.erfc(mid / math.sqrt(2.0)) > alpha_two_sided else (lo, mid)
    return 0.5 * (lo + hi)


def _statistics(a, va, b, vb):
    z = (a - b) / np.sqrt(va + vb)
    pooled = (a.sum() - b.sum()) / math.sqrt(va.sum() + vb.sum())
    return z, float(np.abs(z).max()), float(pooled)


def _agrees(a, va, b, vb):
    _, zmax, pooled = _statistics(a, va, b, vb)
    return zmax < _z_crit(0.5 * ALPHA / a.size) and abs(pooled) < _z_crit(0.5 * ALPHA)


def test_single_scattering_agrees_with_pathtracer(tmp_path):
    pt = need("pathtracer")
    import mitsuba_method

    scene_file = tmp_path / "scene.json"
    scene_file.write_text(json.dumps(SCENE))
    subprocess.run([pt, str(scene_file), "--spp", "16384", "--max-depth", "1", "--seed", "1", "--quiet",
                    "--out", str(tmp_path / "pt.exr")], check=True)
    ref = read_exr(str(tmp_path / "pt.exr"))
    b, vb = ref.channel("medium").astype(float), ref.channel("medium.var").astype(float)
    r = mitsuba_method.render(SCENE, 4096, seed=7, threads=1, max_scatter=1)
    a, va = r["Y"], r["Y.var"]
    assert a.shape == b.shape == (6, 8)
    assert np.all(va > 0) and np.all(vb > 0), "every pixel sees the beam: both variances must be positive"

    z, zmax, pooled = _statistics(a, va, b, vb)
    if not _agrees(a, va, b, vb):
        write_exr(str(tmp_path / "mitsuba.exr"), {"Y": a.astype(np.float32), "Y.var": va.astype(np.float32),
                                                  "z": z.astype(np.float32)})
        pytest.fail(f"Mitsuba and the path tracer disagree: max|z| = {zmax:.2f} (bound "
                    f"{_z_crit(0.5 * ALPHA / a.size):.2f}), pooled z = {pooled:.2f}; images in {tmp_path}")
    # the test's power: a mirrored camera (either axis) must be caught
    assert not _agrees(a[:, ::-1], va[:, ::-1], b, vb)
    assert not _agrees(a[::-1], va[::-1], b, vb)


def _run(tmp_path, scene, spp="4", seed="3", *extra):
    f = tmp_path / "s.json"
    f.write_text(json.dumps(scene))
    out = tmp_path / "o.exr"
    p = subprocess.run([sys.executable, str(METHOD), str(f), str(out), spp, seed, *extra], capture_output=True,
                       text=True)
    return p, out


@pytest.mark.parametrize("change, words", [
    ({"geometry": [{"type": "plane", "point": [0, -1, 0], "normal": [0, 1, 0]}]}, "geometry"),
    ({"beams": [{"position": [-6, 0, 0], "direction": [1, 0, 0], "B_l": 0}]}, "pencil"),
    ({"medium": {"sigma_t": 1, "albedo": 0.5, "slab": {"z0": -1, "z1": 1}}}, "slab"),
    ({"medium": {"sigma_t": 1, "albedo": 0.5, "density": {"type": "exponential", "rho0": 1,
                                                          "scale_height": 2}}}, "constant density"),
])
def test_refuses_what_it_cannot_map(tmp_path, change, words):
    p, out = _run(tmp_path, {**SCENE, **change})
    assert p.returncode == 2, p.stderr
    assert words in p.stderr and p.stderr.count("\n") == 1
    assert not out.exists()


def test_writes_channels_time_and_is_thread_independent(tmp_path):
    small = {**SCENE, "camera": {**SCENE["camera"], "width": 4, "height": 3}}
    p1, out = _run(tmp_path, small, "4", "3", "1")
    assert p1.returncode == 0, p1.stderr
    one = read_exr(str(out))
    p2, out = _run(tmp_path, small, "4", "3", "2")
    assert p2.returncode == 0, p2.stderr
    two = read_exr(str(out))
    assert one.channel("Y").shape == (3, 4) and "Y.var" in one.channels
    assert float(one.meta["wall_time_s"]) > 0
    for c in ("Y", "Y.var"):
        assert np.array_equal(one.channel(c), two.channel(c)), f"{c} depends on the thread count"
    p3, out = _run(tmp_path, small, "4", "4", "1")
    assert not np.array_equal(read_exr(str(out)).channel("Y"), one.channel("Y")), "the seed is not used"


@pytest.mark.parametrize("definition, B", [("rms", 0.121847), ("hwhm", 0.175788), ("sigma", 0.243694),
                                           ("fwhm", 0.043947)])
def test_width_deg_as_documented(definition, B):
    """docs/scene-format.md, "Angular widths": 40 degrees read each way (its table's formulas,
    evaluated by hand, as the page's worked example gives them to four places)."""
    import scene_map

    assert scene_map.lobe_width({"width_deg": 40, "width_definition": definition}, "B", "phase") == \
        pytest.approx(B, rel=2e-5)
