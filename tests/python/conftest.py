"""Fixture compare folders for the report tests, written in the test itself.

make_compare_folder() writes a small but complete compare output
(docs/compare-output.md): Psi grids of a spreading Gaussian beam and camera
images of a beam seen from the side, a noisy reference with a ".var" channel,
three methods with known distortions at three budgets, path tracer
convergence rows, and results rows whose numbers are computed here from the
arrays with the contract's formulas. Tests compare the report against these
rows; the fixtures that hold such folders are the tests' own
(test_reports.py, test_reports_error.py, through test_reports_fixtures.py).
"""
from __future__ import annotations

import json
import os
import sys
import warnings
import zlib

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

with warnings.catch_warnings():  # pyparsing 3.3 deprecations inside matplotlib 3.8's import; not ours
    warnings.simplefilter("ignore", DeprecationWarning)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import matplotlib._mathtext  # noqa: F401

from reports.exr import write_exr  # noqa: E402

COLUMNS = ["config_id", "params", "kind", "method", "budget", "budget_unit", "rel_rms", "max_rel", "p95_rel",
           "noise_floor", "above_noise", "region", "wall_time_s", "preprocess_s", "reference", "reference_time_s",
           "output", "reference_output", "seed", "method_noise", "rel_rms_se", "elements", "samples_done"]
PSI_GEOM = {"beam": 0, "z_max": 8.0, "nz": 40, "r_max": 1.6, "nr": 16}
IMG_W, IMG_H = 48, 32
# Method distortions: (gain, width factor); a method converges to its own biased answer as budget grows.
METHODS = {"single": (0.6, 0.7), "direct": (1.25, 1.3), "proposed": (1.08, 1.05)}
BUDGETS = [16, 64, 256]


def _psi(sigma_s: float, width: float = 1.0) -> np.ndarray:
    nz, nr = PSI_GEOM["nz"], PSI_GEOM["nr"]
    z = (np.arange(nz) + 0.5) * PSI_GEOM["z_max"] / nz
    r = (np.arange(nr) + 0.5) * PSI_GEOM["r_max"] / nr
    w2 = (0.02 + 0.03 * z ** 2) * width ** 2
    m0 = np.exp(-0.05 * z) * (1 - np.exp(-sigma_s * z))
    return (m0 / (np.pi * w2))[:, None] * np.exp(-r[None, :] ** 2 / w2[:, None])


def _image(sigma_s: float, width: float = 1.0) -> np.ndarray:
    x = (np.arange(IMG_W) + 0.5) / IMG_W * 8.0
    y = (np.arange(IMG_H) + 0.5 - IMG_H / 2) / IMG_H * 4.0
    w2 = (0.05 + 0.02 * x ** 2) * width ** 2
    return sigma_s * (np.exp(-0.3 * x) / np.sqrt(w2))[None, :] * np.exp(-y[:, None] ** 2 / w2[None, :])


def metrics(x: np.ndarray, ref: np.ndarray, var: np.ndarray, mask: np.ndarray) -> dict:
    """The contract's error measures over mask (eps_floor = 1e-3 of the reference's maximum)."""
    d, rf, v = x[mask], ref[mask], var[mask]
    rel = np.abs(d - rf) / np.maximum(np.abs(rf), 1e-3 * np.abs(rf).max())
    rms = float(np.linalg.norm(d - rf) / np.linalg.norm(rf))
    nf = float(np.sqrt(v.sum()) / np.linalg.norm(rf))
    # docs/compare-output.md: se(rel_rms^2) = sqrt(4 sum d^2 v + 2 sum v^2) / sum ref^2 (x deterministic here).
    se2 = np.sqrt(4 * np.sum((d - rf) ** 2 * v) + 2 * np.sum(v ** 2)) / np.sum(rf ** 2)
    return {"rel_rms": rms, "max_rel": float(rel.max()), "p95_rel": float(np.percentile(rel, 95)),
            "noise_floor": nf, "above_noise": bool(rms > 3 * nf), "rel_rms_se": float(se2 / (2 * rms))}


def make_compare_folder(root: str, name: str = "fixture sweep", sigma_s_values=(0.5, 0.95),
                        noise: float = 0.02) -> dict:
    """Writes a compare folder under root; returns {"folder", "rows"} (rows as written to results.json)."""
    rng = np.random.default_rng(7)
    os.makedirs(root, exist_ok=True)
    rows = []
    for ci, ss in enumerate(sigma_s_values):
        cid = f"c{ci:02d}-{zlib.crc32(repr(ss).encode()):08x}"
        cdir = os.path.join(root, "configs", cid)
        os.makedirs(cdir, exist_ok=True)
        scene = {"name": "fixture", "medium": {"sigma_t": 1.0, "albedo": ss},
                 "phase": {"type": "gaussian", "width_deg": 40, "width_definition": "fwhm"},
                 "beams": [{"position": [-4, 0, 0], "direction": [1, 0, 0], "B_l": 0.005, "power": 1}],
                 "camera": {"width": IMG_W, "height": IMG_H}, "psi": PSI_GEOM}
        with open(os.path.join(cdir, "scene.json"), "w") as f:
            json.dump(scene, f, indent=1)
        params = {"medium.albedo": ss}
        for kind, truth, ref_method, unit_ref in (("psi", _psi, "photon_count", "photons"),
                                                  ("image", _image, "pathtracer", "spp")):
            ch = "psi" if kind == "psi" else "medium"
            exact = truth(ss)
            sd = noise * exact + 1e-4 * exact.max()
            ref = exact + sd * rng.standard_normal(exact.shape)
            var = sd ** 2
            ref_rel = f"configs/{cid}/{kind}_reference.exr"
            ref_desc = f"{ref_method} {unit_ref}=4096 seed=1"
            write_exr(os.path.join(root, ref_rel), {ch: ref, ch + ".var": var},
                      {"method": ref_method, "seed": 1, "samples": 4096, "code_version": "abc123",
                       "wall_time_s": 12.5, "preprocess_s": 0, "tool": "fixture"})
            mask = np.ones(exact.shape, bool)
            region = "all pixels"
            if kind == "psi":
                mask[:, 0] = False
                region = "psi bins r >= dr (axis spike excluded)"
            runs = [(m, b, "steps", truth(ss, METHODS[m][1]) * METHODS[m][0] * (1 + 0.5 / b)) for m in METHODS
                    for b in BUDGETS]
            if kind == "image":  # path tracer convergence against the reference
                for spp in (1, 4, 16):
                    s = sd * np.sqrt(4096 / spp) * 0.2
                    runs.append(("pathtracer", spp, "spp", exact + s * rng.standard_normal(exact.shape)))
            for m, b, unit, x in runs:
                out_rel = f"configs/{cid}/{kind}_{m}_{b}.exr"
                wall = 0.001 * b * (3 if m == "proposed" else 1) if m != "pathtracer" else 0.05 * b
                write_exr(os.path.join(root, out_rel), {ch: x},
                          {"method": m, "seed": 1, "samples": b, "code_version": "abc123",
                           "wall_time_s": wall, "preprocess_s": 0.01 if m == "proposed" else 0, "tool": "fixture"})
                row = {"config_id": cid, "params": params, "kind": kind, "method": m, "budget": b,
                       "budget_unit": unit, **metrics(x, ref, var, mask), "region": region, "wall_time_s": wall,
                       "preprocess_s": 0.01 if m == "proposed" else 0.0, "reference": ref_desc,
                       "reference_time_s": 12.5, "output": out_rel, "reference_output": ref_rel,
                       "seed": 2 if m == "pathtracer" else None, "method_noise": None, "elements": int(mask.sum()),
                       "samples_done": b}
                rows.append({k: row[k] for k in COLUMNS})
    sweep = {"name": name, "base_scene": "scenes/paper_like.json", "axes": {"medium.albedo": list(sigma_s_values)},
             "methods": list(METHODS), "reference": {"spp": 4096, "photons": 2000000},
             "metrics": {"psi_axis_bins": 1, "floor_fraction": 1e-3, "above_noise_factor": 3}}
    prov = {"code_version": "abc123", "command": "compare sweep scenes/fixture.json --out " + root,
            "started": "2026-12-13T18:00:00Z", "finished": "2026-12-13T18:05:00Z",
            "machine": {"cores": 2, "threads_used": 2}, "cache_dir": "/tmp/cache", "sweep_file": "scenes/fixture.json"}
    for fname, obj in (("sweep.json", sweep), ("provenance.json", prov),
                       ("results.json", {"columns": COLUMNS, "rows": rows})):
        with open(os.path.join(root, fname), "w") as f:
            json.dump(obj, f, indent=1)
    with open(os.path.join(root, "results.csv"), "w") as f:
        cols = [c for c in COLUMNS if c != "params"] + ["param:" + k for k in params]
        f.write(",".join(cols) + "\n")
        for r in rows:
            vals = [r[c] for c in COLUMNS if c != "params"] + [r["params"][k] for k in params]
            f.write(",".join("" if v is None else (str(v).lower() if isinstance(v, bool) else str(v)) for v in vals)
                    + "\n")
    return {"folder": root, "rows": rows}


def pytest_configure(config):
    # matplotlib 3.8's mathtext calls pyparsing names that pyparsing 3.3 deprecates (log tick labels); not ours.
    config.addinivalue_line("filterwarnings", "ignore:.* deprecated - use .*:DeprecationWarning")
    config.addinivalue_line("filterwarnings", "ignore:'.*' argument is deprecated, use .*:DeprecationWarning")
