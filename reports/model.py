"""The report's data model: figures, the report being built, and labels.

builder.py fills a Report; html.py and tables.py render it. They import this
module, never builder.py, so the page code and the builder do not import each
other.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from . import paper
from .exr import ExrData
from .loader import Dataset, Row, fmt_value

CHANNEL = {"psi": "psi", "image": "medium"}
RESOLVE_WIDTH, RESOLVE_FRACTION = 0.05, 0.1  # defaults of the sweep's metrics.resolve_width / resolve_fraction


@dataclass
class Figure:
    file: str          # relative to the report folder
    section: str       # "psi maps", "image maps", "time", "param"
    title: str
    caption: str
    config_id: str | None = None
    kind: str | None = None


@dataclass
class Report:
    ds: Dataset
    out_dir: str
    exrs: dict[str, ExrData]
    figures: list[Figure] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)    # consistency findings shown on the page
    paper: paper.PaperComparison | None = None
    command: str = ""  # the command that built this report

    def resolve_rule(self) -> str:
        """The sweep's rule for `resolved`, in words."""
        w = self.ds.metric("resolve_width", RESOLVE_WIDTH)
        f = self.ds.metric("resolve_fraction", RESOLVE_FRACTION)
        return f"half-width of the 95% interval ≤ max({w:g}, {f:g} × error)"

    def flag(self, r: Row) -> str:
        """"resolved" | "unresolved" | "unknown" (resolved null) | "broken" (no error value: non-finite output).

        From the row's `resolved` alone; above_noise stays in results.json for old readers and is never used here."""
        if r.error is None or r.rel_rms is None:
            return "broken"
        return "unknown" if r.resolved is None else ("resolved" if r.resolved else "unresolved")


def config_label(ds: Dataset, cid: str) -> str:
    params = next((r.params for r in ds.rows if r.config_id == cid), {})
    ps = ", ".join(f"{k}={fmt_value(v)}" for k, v in params.items())
    return f"{cid}: {ps}" if ps else cid
