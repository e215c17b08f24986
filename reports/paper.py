"""The paper's published RMS errors next to the measured ones.

The paper (section 5, Figs. 3 and 4) prints, for sigma_t = 1, sigma_s = 0.95,
"d theta = 40 degs": Psi RMS against photon counting proposed 0.20, direct
(Eq. 15) 0.31, single scattering 0.36; image RMS of proposed against path
tracing 0.18. Its exact setup (grid, region, B, camera) is not recoverable
(docs/paper-notes.md), so a measured value "matches" when it lies within
MATCH_TOL of the printed two-digit value, and the ordering
proposed < direct < single is checked separately.

The measured value is the row's `error` (relative RMS with both inputs' noise
taken out), the report's headline: the paper's numbers are against a
reference it treats as exact. A row whose 95% interval is too wide to rank
the method (resolved false) says so in its verdict.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from .loader import Dataset, Row, best_budget_rows, fmt_interval, interval_below

PUBLISHED = {("psi", "proposed"): 0.20, ("psi", "direct"): 0.31, ("psi", "single"): 0.36,
             ("image", "proposed"): 0.18}
MATCH_TOL = 0.05      # absolute, on a relative RMS error
PAPER_SIGMA_T, PAPER_SIGMA_S = 1.0, 0.95


@dataclass
class PaperLine:
    config_id: str
    kind: str
    method: str
    published: float
    measured: float | None
    row: Row | None
    verdict: str


@dataclass
class PaperComparison:
    applies: bool
    why: str                 # how the sweep was recognised (or why not)
    lines: list[PaperLine]
    statements: list[str]    # plain sentences: what matched and what did not
    phase_desc: dict         # config_id -> phase/beam blocks of its scene, to show the 40-degree mapping


def is_paper_sweep(ds: Dataset) -> tuple[bool, str]:
    if "paper_table" in ds.sweep:  # explicit (docs/sweep-format.md); the name is only a fallback
        on = ds.sweep["paper_table"] is True
        return on, f'sweep.json sets "paper_table": {str(on).lower()}'
    names = [str(ds.sweep.get("name") or "")]
    sf = ds.provenance.get("sweep_file")
    if sf:
        names.append(os.path.splitext(os.path.basename(str(sf)))[0])
    for n in names:
        if "paper" in n.lower():
            return True, f'the sweep is named "{n}"'
    return False, "the sweep is not the paper sweep (neither its name nor its file name contains \"paper\")"


def medium_coefficients(scene: dict, params: dict) -> tuple[float | None, float | None]:
    """(sigma_t, sigma_s) of a configuration, from its scene (either medium form) or its swept params."""
    med = dict(scene.get("medium") or {})
    for k, v in params.items():
        if k.startswith("medium."):
            med[k[7:]] = v
    try:
        if "sigma_t" in med and "albedo" in med:
            st = float(med["sigma_t"])
            return st, st * float(med["albedo"])
        if "sigma_s" in med and "sigma_a" in med:
            ss = float(med["sigma_s"])
            return ss + float(med["sigma_a"]), ss
    except (TypeError, ValueError):
        pass
    return None, None


def _verdict(measured: float | None, published: float, row: Row | None) -> str:
    if row is None:
        return "not measured"
    if measured is None:
        return "no value: the output holds non-finite values"
    d = measured - published
    noise = "" if row.resolved else (f"; but NOT resolved (95% interval "
                                     f"{fmt_interval(row.error, row.error_lo, row.error_hi)} too wide to rank it)")
    if abs(d) <= MATCH_TOL:
        return f"matches (within ±{MATCH_TOL:g}){noise}"
    return f"does not match: {'higher' if d > 0 else 'lower'} by {abs(d):.3f} ({measured / published:.2f}x){noise}"


def compare(ds: Dataset) -> PaperComparison:
    applies, why = is_paper_sweep(ds)
    if not applies:
        return PaperComparison(False, why, [], [], {})
    best = best_budget_rows(ds.rows)
    cfgs = []
    for cid in ds.config_ids():
        params = next(r.params for r in ds.rows if r.config_id == cid)
        st, ss = medium_coefficients(ds.scenes.get(cid, {}), params)
        if st is not None and abs(st - PAPER_SIGMA_T) < 1e-9 and abs(ss - PAPER_SIGMA_S) < 1e-9:
            cfgs.append(cid)
    statements, lines, phase, distances = [], [], {}, {}
    if not cfgs:
        statements.append(f"No configuration of this sweep has sigma_t = {PAPER_SIGMA_T:g}, "
                          f"sigma_s = {PAPER_SIGMA_S:g}; nothing can be set against the paper's numbers.")
        return PaperComparison(True, why, lines, statements, phase)
    for cid in cfgs:
        sc = ds.scenes.get(cid, {})
        phase[cid] = {k: sc[k] for k in ("phase", "beams") if k in sc}
        measured, rows = {}, {}
        for (kind, method), pub in PUBLISHED.items():
            row = next((r for r in best if r.config_id == cid and r.kind == kind and r.method == method), None)
            m = row.error if row else None
            measured[(kind, method)], rows[(kind, method)] = m, row
            v = _verdict(m, pub, row)
            lines.append(PaperLine(cid, kind, method, pub, m, row, v))
            what = "Ψ" if kind == "psi" else "image"
            if row is not None and m is None:
                statements.append(f"{cid}: {what} RMS of {method} has no value (non-finite output), so the "
                                  f"paper's {pub:.2f} cannot be checked.")
            elif m is None:
                statements.append(f"{cid}: {what} RMS of {method} was not measured (no such row), so the "
                                  f"paper's {pub:.2f} cannot be checked.")
            else:
                statements.append(f"{cid}: {what} RMS of {method}: measured {m:.3f} "
                                  f"(95% interval {fmt_interval(row.error, row.error_lo, row.error_hi)}), "
                                  f"paper {pub:.2f}: {v}.")
        distances[cid] = [abs(m - PUBLISHED[k]) for k, m in measured.items() if m is not None]
        ms = [measured[("psi", k)] for k in ("proposed", "direct", "single")]
        if all(x is not None for x in ms):
            order = ms[0] < ms[1] < ms[2]
            rs = [rows[("psi", k)] for k in ("proposed", "direct", "single")]
            apart = interval_below(rs[0], rs[1]) and interval_below(rs[1], rs[2])
            statements.append(f"{cid}: the paper's ordering of Ψ errors, proposed < direct < single, "
                              + ("holds" if order else "does NOT hold")
                              + f" (measured {ms[0]:.3f}, {ms[1]:.3f}, {ms[2]:.3f}"
                              + (")." if apart or not order else "; but the 95% intervals overlap, so the "
                                 "order is not resolved)."))
    full = {c: d for c, d in distances.items() if len(d) == len(PUBLISHED)}
    if len(full) > 1:  # several readings of the paper's setup (e.g. of "d theta = 40 degs"): which is closest
        best_c = min(full, key=lambda c: sum(full[c]))
        params = next(r.params for r in ds.rows if r.config_id == best_c)
        desc = ", ".join(f"{k}={v}" for k, v in params.items()) or best_c
        others = ", ".join(f"{c} {sum(d) / len(d):.3f}" for c, d in full.items() if c != best_c)
        statements.append(f"Of the {len(full)} configurations with all four numbers measured, {best_c} ({desc}) "
                          f"comes closest to the paper: mean absolute difference {sum(full[best_c]) / len(PUBLISHED):.3f} "
                          f"(the others: {others}).")
    return PaperComparison(True, why, lines, statements, phase)
