"""Mitsuba 3 as an outside method of a compare sweep (docs/mitsuba.md).

    python mitsuba_method.py SCENE.json OUT.exr BUDGET SEED [THREADS]

compare runs it as scenes/mitsuba_example.json says (docs/sweep-format.md,
"Outside methods"): SCENE.json is the job's effective scene, BUDGET the
samples per pixel (>= 2, for the variance), SEED the sweep's seed, THREADS
Mitsuba's worker threads (default 1; the output does not depend on it).
It renders the scene with Mitsuba's scalar_rgb variant (no LLVM), its
"volpath" integrator, the homogeneous medium and this folder's plugins for
beamshaft's Gaussian phase function and beam light (scene_map.py says what
maps and how). OUT.exr gets
  Y       the radiance (W / (m^2 sr) per unit beam power), height x width,
          row 0 at the top, each pixel the mean over its area
  Y.var   the variance of that mean, from the per-sample second moment
and the string attributes beamshaft:wall_time_s (mi.render alone) and
beamshaft:preprocess_s (loading the scene dict). A scene it cannot map
exactly is refused with one line on stderr and exit status 2.
"""
from __future__ import annotations

import json
import os
import pathlib
import sys
import tempfile
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(REPO))

VARIANT = "scalar_rgb"  # scalar: no LLVM or CUDA; the pip wheel has no scalar_mono


def _mitsuba(threads: int):
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(VARIANT)
    dr.set_thread_count(max(1, int(threads)))
    import plugins

    plugins.register()
    return mi


def render(scene: dict, spp: int, seed: int, threads: int = 1, max_scatter: int = -1) -> dict:
    """Renders scene; returns {"Y", "Y.var" (height, width) float64 arrays, "wall_time_s", "preprocess_s"}.

    The moment integrator records, per pixel, the mean m1 and the mean square
    m2 of the spp samples (box filter: every sample of a pixel weighs 1), so
    the variance of the mean is (m2 - m1^2) / (spp - 1). The channels are
    Mitsuba's Y of a grey RGB, which equals each of R, G, B. max_scatter:
    scattering events per path (-1: unlimited, as the sweep runs it)."""
    from scene_map import to_mitsuba

    mi = _mitsuba(threads)
    d = to_mitsuba(scene, spp, max_scatter)
    t0 = time.perf_counter()
    mscene = mi.load_dict(d)
    t1 = time.perf_counter()
    mi.render(mscene, seed=int(seed), spp=int(spp))
    t2 = time.perf_counter()
    bmp = mscene.sensors()[0].film().bitmap()
    names = [bmp.struct_()[i].name for i in range(bmp.channel_count())]
    a = np.asarray(bmp, dtype=np.float64)
    m1, m2 = a[..., names.index("nested.Y")], a[..., names.index("m2_nested.Y")]
    var = np.maximum(m2 - m1 * m1, 0.0) / (spp - 1)
    return {"Y": m1, "Y.var": var, "wall_time_s": t2 - t1, "preprocess_s": t1 - t0}


def write_output(out: str, result: dict, meta: dict) -> None:
    """Writes the EXR beside out under a private temporary name, then renames it onto out."""
    from reports.exr import write_exr

    folder = os.path.dirname(os.path.abspath(out))
    fd, tmp = tempfile.mkstemp(prefix=".mitsuba-", suffix=".exr", dir=folder)
    os.close(fd)
    try:
        write_exr(tmp, {"Y": result["Y"].astype(np.float32), "Y.var": result["Y.var"].astype(np.float32)}, meta)
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def main(argv) -> int:
    if len(argv) not in (5, 6):
        print("usage: mitsuba_method.py SCENE.json OUT.exr BUDGET SEED [THREADS]", file=sys.stderr)
        return 2
    from scene_map import Unmappable

    try:
        scene = json.loads(pathlib.Path(argv[1]).read_text())
        spp, seed = int(argv[3]), int(argv[4])
        threads = int(argv[5]) if len(argv) == 6 else 1
        if spp < 2:
            raise ValueError(f"BUDGET (samples per pixel) must be >= 2 for the variance, got {spp}")
        if not (0 <= seed < 2 ** 32) or threads < 1:
            raise ValueError("SEED must be in [0, 2^32) and THREADS >= 1")
        result = render(scene, spp, seed, threads)
    except (Unmappable, ValueError, KeyError, OSError) as e:
        print(f"mitsuba_method: error: {e}", file=sys.stderr)
        return 2
    cam = scene["camera"]
    if result["Y"].shape != (cam["height"], cam["width"]):
        print(f"mitsuba_method: error: rendered {result['Y'].shape}, the camera is "
              f"{cam['height']} x {cam['width']}", file=sys.stderr)
        return 1
    import mitsuba as mi

    meta = {"wall_time_s": f"{result['wall_time_s']:.9g}", "preprocess_s": f"{result['preprocess_s']:.9g}",
            "method": "mitsuba", "mitsuba_version": mi.__version__, "mitsuba_variant": VARIANT,
            "spp": str(spp), "seed": str(seed)}
    write_output(argv[2], result, meta)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
