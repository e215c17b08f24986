"""Fixture folders of today's compare: conftest.make_compare_folder plus the fields rows now carry.

conftest.py writes the first contract's row fields; with_error_fields adds
error, its 95% interval, resolved, timing_repeats and timing to results.json
and results.csv, and the resolve settings to sweep.json. No tests here.
"""
from __future__ import annotations

import json
import os

from conftest import COLUMNS, make_compare_folder

NEW_FIELDS = ("error", "error_lo", "error_hi", "resolved", "timing_repeats", "timing")
RESOLVE_WIDTH, RESOLVE_FRACTION = 0.05, 0.1
# Rows the fixture makes unresolved on purpose: (config index, kind, method, budget) -> unbounded above?
WIDE = {(0, "psi", "single", 256): False, (0, "image", "pathtracer", 1): False, (1, "image", "pathtracer", 16): True}


def resolved_by_rule(error, lo, hi) -> bool:
    return hi is not None and (hi - lo) / 2 <= max(RESOLVE_WIDTH, RESOLVE_FRACTION * error)


def with_error_fields(fx: dict) -> dict:
    """Adds the new row fields to a make_compare_folder folder (results.json, results.csv, sweep.json).

    error from the contract's formula (noise taken out), its interval error ± 1.96 s.e. with the s.e. carried
    over from rel_rms_se; the rows in WIDE get a wide (or unbounded) interval, so some rows are unresolved,
    among them one at its method's largest budget."""
    folder, rows = fx["folder"], fx["rows"]
    cids = list(dict.fromkeys(r["config_id"] for r in rows))
    for r in rows:
        nf, mn, rms = r["noise_floor"], r["method_noise"] or 0.0, r["rel_rms"]
        err = (max(0.0, rms ** 2 - nf ** 2 - mn ** 2) / (1 - nf ** 2)) ** 0.5
        se_b2 = 2 * rms * r["rel_rms_se"] / (1 - nf ** 2)
        se = se_b2 / (2 * err) if err > 0 else se_b2 ** 0.5
        lo, hi = max(0.0, err - 1.96 * se), err + 1.96 * se
        wide = WIDE.get((cids.index(r["config_id"]), r["kind"], r["method"], r["budget"]))
        if wide is not None:
            lo, hi = 0.5 * err, None if wide else 1.6 * err
        mc = r["method"] == "pathtracer"
        r.update(error=err, error_lo=lo, error_hi=hi, resolved=resolved_by_rule(err, lo, hi),
                 timing_repeats=1 if mc else 5, timing="single run" if mc else "min of 5 after a warm-up")
    columns = COLUMNS + list(NEW_FIELDS)
    with open(os.path.join(folder, "results.json"), "w") as f:
        json.dump({"columns": columns, "rows": rows}, f, indent=1)
    keys = list(rows[0]["params"])
    with open(os.path.join(folder, "results.csv"), "w") as f:
        cols = [c for c in columns if c != "params"]
        f.write(",".join(cols + ["param:" + k for k in keys]) + "\n")
        for r in rows:
            vals = [r[c] for c in cols] + [r["params"][k] for k in keys]
            f.write(",".join("" if v is None else (str(v).lower() if isinstance(v, bool) else str(v)) for v in vals)
                    + "\n")
    sp = os.path.join(folder, "sweep.json")
    sweep = json.load(open(sp))
    sweep["metrics"].update(resolve_width=RESOLVE_WIDTH, resolve_fraction=RESOLVE_FRACTION)
    json.dump(sweep, open(sp, "w"), indent=1)
    return fx


def make_folder(root: str, **kw) -> dict:
    return with_error_fields(make_compare_folder(root, **kw))
