"""compare/flip.h against the reference implementation of FLIP (pip package flip-evaluator 1.7, NVlabs).

Each case writes two EXRs, runs the test-only probe (tests/compare/tools/flip_probe.cpp: our C++ on the
files) and flip_evaluator.evaluate on the same arrays, and compares the per-pixel maps, the means and, for
HDR, the exposure range.

Tolerances (both implementations compute in float32):
- Exposure range and count: equal. Both compute the range in float from the same luminance and median, so
  start/stop agree to a few ulp and the count (a ceil of their difference) agrees exactly.
- Map, per pixel: 5e-4 absolute. Rounding (~1e-7 relative) differs between the two: other summation orders
  (our filters pair the taps at +-j), cbrt for pow(x, 1/3), a derived colour matrix. Most of the map is
  Lipschitz in those values, but the feature term is sqrt(|edge_ref - edge_test| / sqrt 2) and the colour
  term HyAB^0.7, whose slopes are unbounded near 0: an edge difference of 1e-7 becomes sqrt(0.7e-7) ~ 3e-4.
  Seen: <= 1e-5.
- Mean: 5e-5 absolute. Per-pixel differences average far below the pixel bound (they are rounding, of either
  sign), and the reference sums the map in float32 one pixel after another: n u mean ~ 2e-5 at n = 3072 pixels
  (u = 6e-8); we sum in double.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
from conftest_tools import BUILD, REPO, need  # noqa: E402

from reports.exr import read_exr, write_exr  # noqa: E402

flip = pytest.importorskip("flip_evaluator", reason="flip-evaluator (the reference FLIP) is not installed")

PROBE = BUILD / "tests" / "flip_probe"
MAP_TOL = 5e-4
MEAN_TOL = 5e-5
H, W = 48, 64


def _probe():
    if not PROBE.is_file():
        pytest.skip("flip_probe not built in BS_BUILD_DIR")
    return str(PROBE)


def _ours(tmp_path, ref: np.ndarray, test: np.ndarray, hdr: bool, extra=(), srgb=False):
    """Our FLIP of the two arrays (HxW grey or HxWx3) through EXR files: (json, map)."""
    names = ["medium"] if ref.ndim == 2 else ["R", "G", "B"]
    paths = []
    for label, img in (("ref", ref), ("test", test)):
        planes = {names[0]: img} if ref.ndim == 2 else {n: img[..., i] for i, n in enumerate(names)}
        p = str(tmp_path / f"{label}.exr")
        write_exr(p, {k: v.astype(np.float32) for k, v in planes.items()})
        paths.append(p)
    map_path = str(tmp_path / "flip.exr")
    cmd = [_probe(), paths[0], paths[1], ",".join(names), "--map", map_path, *extra]
    if not hdr:
        cmd.append("--ldr")
    if srgb:
        cmd.append("--srgb")
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout), read_exr(map_path).channel("flip")


def _theirs(ref: np.ndarray, test: np.ndarray, hdr: bool, params=None, srgb=False):
    rgb = [np.ascontiguousarray(np.repeat(a[..., None], 3, 2) if a.ndim == 2 else a, dtype=np.float32)
           for a in (ref, test)]
    fmap, mean, used = flip.evaluate(rgb[0], rgb[1], "HDR" if hdr else "LDR", inputsRGB=srgb, applyMagma=False,
                                     parameters=dict(params or {}))
    return np.asarray(fmap, dtype=np.float64).reshape(ref.shape[:2]), float(mean), used


def _agree(tmp_path, ref, test, hdr, params=None, srgb=False, min_mean=1e-3):
    extra = []
    for key, opt in (("ppd", "--ppd"), ("startExposure", "--start"), ("stopExposure", "--stop")):
        if params and key in params:
            extra += [opt, repr(float(params[key]))]
    res, ours_map = _ours(tmp_path, ref, test, hdr, extra, srgb)
    their_map, their_mean, used = _theirs(ref, test, hdr, params, srgb)
    assert their_mean > min_mean, "a case where FLIP is ~0 tests nothing"
    worst = float(np.abs(ours_map - their_map).max())
    assert worst <= MAP_TOL, f"map differs by {worst} at {np.unravel_index(np.abs(ours_map - their_map).argmax(), ref.shape[:2])}"
    assert abs(res["mean"] - their_mean) <= MEAN_TOL, (res["mean"], their_mean)
    if hdr:
        assert res["exposures"] == used["numExposures"]
        assert res["start_exposure"] == pytest.approx(used["startExposure"], abs=1e-5)
        assert res["stop_exposure"] == pytest.approx(used["stopExposure"], abs=1e-5)
    else:
        assert res["exposures"] == 0
    return res, their_mean


def _blob():
    y, x = np.mgrid[0:H, 0:W]
    return np.exp(-((x - 30.0) ** 2 + (y - 20.0) ** 2) / 150.0)


def _noisy(img, amplitude, seed, top=None):
    rng = np.random.default_rng(seed)
    out = np.clip(img * (1 + amplitude * rng.standard_normal(img.shape)), 0, top)
    return out


def _cases():
    rng = np.random.default_rng(11)
    blob = _blob()
    smooth_ref = 0.05 + 0.8 * blob
    shifted = np.roll(smooth_ref, 2, axis=1) * 0.9  # smooth, moved and darker
    hdr_ref = (0.01 + 50 * blob) * np.exp(rng.normal(0, 2.0, (H, W)))  # ~2^15 of range
    colour = rng.random((H, W, 3)) * blob[..., None] + 0.02
    return {
        "smooth": (smooth_ref, shifted),
        "noisy": (smooth_ref, _noisy(smooth_ref, 0.3, 1, 1.0)),
        "high dynamic range": (hdr_ref, _noisy(hdr_ref, 0.2, 2)),
        "colour": (colour, _noisy(colour, 0.2, 3, 1.0)),
    }


@pytest.mark.parametrize("name", ["smooth", "noisy", "high dynamic range", "colour"])
@pytest.mark.parametrize("hdr", [True, False], ids=["HDR", "LDR"])
def test_flip_agrees_with_reference(tmp_path, name, hdr):
    ref, test = _cases()[name]
    if not hdr:  # LDR needs [0,1]: a fixed Reinhard curve on the HDR cases
        ref, test = ref / (1 + ref), test / (1 + test)
    _agree(tmp_path, ref, test, hdr)


def test_flip_options_agree_with_reference(tmp_path):
    """Another viewing distance, given exposures, and sRGB-encoded LDR input."""
    ref, test = _cases()["high dynamic range"]
    _agree(tmp_path, ref, test, True, {"ppd": 30.0})
    _agree(tmp_path, ref, test, True, {"startExposure": -6.0, "stopExposure": 1.5})
    cref, ctest = _cases()["colour"]
    _agree(tmp_path, cref, ctest, False, srgb=True)


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    """Small renders of the paper-like scene: path tracer at 16 and 4 spp, narrow-beam (proposed)."""
    folder = tmp_path_factory.mktemp("flip_renders")
    scene = str(REPO / "scenes" / "paper_like.json")
    size = ["--set", "camera.width=64", "--set", "camera.height=48", "--quiet", "--threads", "1"]
    out = {}
    pt = need("pathtracer")
    for spp in (16, 4):
        p = folder / f"pt{spp}.exr"
        subprocess.run([pt, scene, *size, "--spp", str(spp), "--seed", str(spp), "--out", str(p), "--png", str(folder / f"pt{spp}.png")],
                       check=True, capture_output=True, timeout=600)
        out[f"pt{spp}"] = read_exr(str(p)).channel("medium")
    p = folder / "nb.exr"
    subprocess.run([need("narrowbeam"), "render", scene, *size, "--out", str(p), "--png", "none"],
                   check=True, capture_output=True, timeout=600)
    out["nb"] = read_exr(str(p)).channel("medium")
    return out


@pytest.mark.parametrize("test_name", ["pt4", "nb"])
@pytest.mark.parametrize("hdr", [True, False], ids=["HDR", "LDR"])
def test_flip_agrees_with_reference_on_renders(tmp_path, renders, test_name, hdr):
    ref, test = renders["pt16"], renders[test_name]
    assert np.median(ref) > 0  # else the reference has no automatic exposure range
    if not hdr:  # radiance to [0,1] by one scale for both (the reference's 99th percentile to 0.9)
        s = 0.9 / np.percentile(ref, 99)
        ref, test = np.clip(ref * s, 0, 1), np.clip(test * s, 0, 1)
    _agree(tmp_path, ref, test, hdr)
