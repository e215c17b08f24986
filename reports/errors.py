"""The one exception the report builder raises for bad input.

Every problem with the compare folder (missing file, corrupt EXR, empty or
malformed results table) becomes a ReportError whose message names the file
and the problem, so the CLI can print one line instead of a traceback.
"""


class ReportError(Exception):
    """Bad or incomplete compare output; the message is meant for the user."""
