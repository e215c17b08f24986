"""beamshaft reports: turns a compare output folder (docs/compare-output.md) into
a static HTML report (index.html + PNG figures).

    python -m reports OUT_FOLDER [--out REPORT_DIR]

Library use: reports.build(folder, out_dir=None) -> path of index.html;
raises reports.ReportError (message for the user) on bad input.
"""
from .builder import build
from .errors import ReportError

__all__ = ["build", "ReportError"]
