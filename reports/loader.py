"""Loading and validating a compare output folder (docs/compare-output.md).

Everything is checked before any figure is drawn, so a bad folder fails with
one message naming the file and the problem. Rows come from results.json;
results.csv is used only when the JSON is absent.
"""
from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass, field

from .errors import ReportError

# Fields every results row carries (null where not applicable).
ROW_FIELDS = (
    "config_id", "params", "kind", "method", "budget", "budget_unit", "rel_rms", "max_rel", "p95_rel",
    "noise_floor", "above_noise", "region", "wall_time_s", "preprocess_s", "reference",
    "reference_time_s", "output", "reference_output", "error", "error_lo", "error_hi", "resolved",
    "timing_repeats", "timing",
)
FLOAT_FIELDS = ("rel_rms", "max_rel", "p95_rel", "noise_floor", "wall_time_s", "preprocess_s", "reference_time_s",
                "error", "error_lo", "error_hi")
KINDS = ("psi", "image")
KIND_NAME = {"psi": "Ψ grid", "image": "image"}
# Display order of methods; others follow alphabetically.
METHOD_ORDER = ("photon_count", "pathtracer", "single", "direct", "proposed")


def method_sort_key(m: str):
    return (METHOD_ORDER.index(m) if m in METHOD_ORDER else len(METHOD_ORDER), m)


def is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def fmt_value(v) -> str:
    """A swept value as text: numbers with %g, anything else as is."""
    return f"{v:g}" if is_num(v) else str(v)


def fmt_interval(error, lo, hi) -> str:
    """"0.68 [0.66, 0.70]": one number of decimals for all three, enough for two significant digits of the
    error and one of the half-width; an unbounded interval (hi null: reference too noisy) as "[lo, ∞)"."""
    if error is None:
        return "–"
    def dec(v):
        return 1 - math.floor(math.log10(v)) if v > 0 and math.isfinite(v) else 2
    d = max(2, dec(error if error > 0 else (hi or 0)))
    if lo is not None and hi is not None and hi > lo:
        d = max(d, dec((hi - lo) / 2) - 1)
    d = min(d, 6)
    f = lambda v: "?" if v is None else f"{v:.{d}f}"  # noqa: E731
    if lo is None and hi is None:
        return f(error)
    return f"{f(error)} [{f(lo)}, " + (f"{f(hi)}]" if hi is not None else "∞)")


@dataclass
class Row:
    config_id: str
    params: dict
    kind: str
    method: str
    budget: int | None
    budget_unit: str | None
    rel_rms: float | None
    max_rel: float | None
    p95_rel: float | None
    noise_floor: float | None
    above_noise: bool | None
    region: str | None
    wall_time_s: float | None
    preprocess_s: float | None
    reference: str | None
    reference_time_s: float | None
    output: str | None
    reference_output: str | None
    error: float | None = None       # relative RMS error with both inputs' noise taken out (the headline)
    error_lo: float | None = None    # its 95% interval; error_hi None: unbounded (reference too noisy)
    error_hi: float | None = None
    resolved: bool | None = None     # the interval is narrow enough to rank the method
    timing_repeats: int | None = None  # wall_time_s is the minimum of this many timed runs
    timing: str | None = None        # how the time was measured, e.g. "min of 5 after a warm-up"
    index: int = 0  # position in results.json, for stable ids
    extra: dict = field(default_factory=dict)  # further columns (seed, method_noise, elements, samples_done ...)


@dataclass
class Dataset:
    folder: str
    sweep: dict
    provenance: dict
    rows: list[Row]
    scenes: dict[str, dict] = field(default_factory=dict)  # config_id -> effective scene
    source: str = "results.json"

    def path(self, rel: str) -> str:
        return os.path.join(self.folder, rel)

    @property
    def name(self) -> str:
        return str(self.sweep.get("name") or os.path.basename(os.path.normpath(self.folder)))

    def config_ids(self) -> list[str]:
        seen = []
        for r in self.rows:
            if r.config_id not in seen:
                seen.append(r.config_id)
        return seen

    def param_keys(self) -> list[str]:
        keys = []
        for r in self.rows:
            for k in r.params:
                if k not in keys:
                    keys.append(k)
        return keys

    def metric(self, key: str, default: float) -> float:
        """A setting of the sweep's "metrics" block (psi_axis_bins, floor_fraction, resolve_width, resolve_fraction)."""
        m = self.sweep.get("metrics")
        v = m.get(key) if isinstance(m, dict) else None
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else default

    def methods(self, kind: str | None = None) -> list[str]:
        ms = {r.method for r in self.rows if kind is None or r.kind == kind}
        return sorted(ms, key=method_sort_key)


def _read_json(path: str, what: str) -> dict:
    if not os.path.isfile(path):
        raise ReportError(f"{path}: {what} is missing")
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ReportError(f"{path}: {what} is not valid JSON: {e}") from None


def _num(v, where: str, key: str) -> float | None:
    if v is None or v == "":
        return None
    if isinstance(v, bool):
        raise ReportError(f"{where}: {key}: expected a number, got {v!r}")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ReportError(f"{where}: {key}: expected a number, got {v!r}") from None
    return None if math.isnan(x) else x


def _bool(v, where: str, key: str) -> bool | None:
    if v is None or v == "":
        return None
    if isinstance(v, bool):
        return v
    if isinstance(v, str) and v.lower() in ("true", "false", "1", "0"):
        return v.lower() in ("true", "1")
    if isinstance(v, (int, float)) and v in (0, 1):
        return bool(v)
    raise ReportError(f"{where}: {key}: expected true/false, got {v!r}")


def _parse_row(raw: dict, where: str, index: int) -> Row:
    if not isinstance(raw, dict):
        raise ReportError(f"{where}: expected an object, got {type(raw).__name__}")
    missing = [k for k in ROW_FIELDS if k not in raw]
    if missing:
        raise ReportError(f"{where}: missing field(s) {', '.join(missing)}")
    kind = raw["kind"]
    if kind not in KINDS:
        raise ReportError(f"{where}: kind: expected one of {', '.join(KINDS)}, got {kind!r}")
    params = raw["params"] if raw["params"] is not None else {}
    if not isinstance(params, dict):
        raise ReportError(f"{where}: params: expected an object")
    if not raw["config_id"] or not raw["method"]:
        raise ReportError(f"{where}: config_id and method must be non-empty")
    vals = {k: _num(raw[k], where, k) for k in FLOAT_FIELDS}
    budget = _num(raw["budget"], where, "budget")
    repeats = _num(raw["timing_repeats"], where, "timing_repeats")
    if vals["error"] is None and (vals["error_lo"] is not None or vals["error_hi"] is not None):
        raise ReportError(f"{where}: error is null but its interval is not")
    return Row(
        config_id=str(raw["config_id"]), params=params, kind=kind, method=str(raw["method"]),
        budget=None if budget is None else int(budget), budget_unit=raw["budget_unit"],
        above_noise=_bool(raw["above_noise"], where, "above_noise"), region=raw["region"],
        reference=raw["reference"], output=raw["output"], reference_output=raw["reference_output"],
        resolved=_bool(raw["resolved"], where, "resolved"), timing_repeats=None if repeats is None else int(repeats),
        timing=None if raw["timing"] is None else str(raw["timing"]), index=index,
        extra={k: v for k, v in raw.items() if k not in ROW_FIELDS}, **vals,
    )


def _rows_from_csv(path: str) -> list[dict]:
    """CSV rows with "param:<key>" columns folded back into params (numbers where they parse)."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            rows = []
            for rec in reader:
                params = {}
                out = {}
                for k, v in rec.items():
                    if k is None:
                        raise ReportError(f"{path}: line {reader.line_num}: more cells than columns")
                    if k.startswith("param:"):
                        if v not in ("", None):
                            try:
                                params[k[6:]] = float(v)
                            except ValueError:
                                params[k[6:]] = v
                    else:
                        out[k] = None if v == "" else v
                out["params"] = params
                rows.append(out)
            return rows
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise ReportError(f"{path}: cannot read results table: {e}") from None


def load(folder: str) -> Dataset:
    """Reads and validates sweep.json, provenance.json, the results table and the config scenes."""
    if not os.path.isdir(folder):
        raise ReportError(f"{folder}: compare output folder does not exist")
    sweep = _read_json(os.path.join(folder, "sweep.json"), "sweep file")
    provenance = _read_json(os.path.join(folder, "provenance.json"), "provenance file")
    jpath, cpath = os.path.join(folder, "results.json"), os.path.join(folder, "results.csv")
    if os.path.isfile(jpath):
        table = _read_json(jpath, "results table")
        raw_rows = table.get("rows") if isinstance(table, dict) else None
        if not isinstance(raw_rows, list):
            raise ReportError(f"{jpath}: expected an object with a \"rows\" list")
        source = jpath
    elif os.path.isfile(cpath):
        raw_rows, source = _rows_from_csv(cpath), cpath
    else:
        raise ReportError(f"{folder}: no results table (results.json or results.csv)")
    if not raw_rows:
        raise ReportError(f"{source}: results table is empty (no rows): the sweep produced no results")
    rows = [_parse_row(r, f"{source}: row {i + 1}", i) for i, r in enumerate(raw_rows)]
    scenes = {}
    for cid in dict.fromkeys(r.config_id for r in rows):
        p = os.path.join(folder, "configs", cid, "scene.json")
        scenes[cid] = _read_json(p, f"scene of configuration {cid}") if os.path.isfile(p) else {}
    return Dataset(folder=folder, sweep=sweep, provenance=provenance, rows=rows, scenes=scenes,
                   source=os.path.basename(source))


def best_budget_rows(rows: list[Row]) -> list[Row]:
    """Per (config, kind, method) the row with the largest budget: the method's main result."""
    best: dict[tuple, Row] = {}
    for r in rows:
        k = (r.config_id, r.kind, r.method)
        if k not in best or (r.budget or 0) > (best[k].budget or 0):
            best[k] = r
    return sorted(best.values(), key=lambda r: r.index)


def interval_below(a: Row, b: Row) -> bool:
    """a's 95% interval lies wholly below b's: the two errors are told apart (ranked), not just ordered."""
    return a.error_hi is not None and b.error_lo is not None and a.error_hi < b.error_lo
