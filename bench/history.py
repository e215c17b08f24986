"""Benchmark history: record a benchmark's tables, compare the last two runs.

    python bench/history.py record [--history FILE] -- ./build/bench/bench_photon_count --rounds 2
    python bench/history.py compare [--history FILE] [--bench NAME] [--threshold 0.1]

`record` runs the command, echoes its output, parses every Markdown table it
prints (the benchmarks all print their figures that way) and appends one JSON
line to the history file: the command, the code version, the time, the load
average and the tables. `compare` matches the last two records of the same
command row by row (rows are keyed by their non-numeric cells and their
position among equal keys) and prints new/old for every numeric cell, marking
changes beyond the threshold: a performance regression shows as a ratio, as
with asv or pytest-benchmark. The benchmarks' own side-by-side ratios remain
the way to quote a speed-up; the history is for noticing one after the fact.

The history file is rewritten atomically (a temporary file in its folder,
then a rename), so a full disk or an interrupt leaves the old file whole.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEFAULT_HISTORY = Path("out") / "bench-history.jsonl"
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


class HistoryError(Exception):
    """Bad input or an unusable history file: one line for the user."""


def parse_number(cell: str) -> float | None:
    """The number a table cell starts with ('12.5 (first <= 1%)' -> 12.5), or None."""
    head = cell.strip().split(" ", 1)[0].rstrip("x%")
    return float(head) if _NUMBER.match(head) else None


def parse_tables(text: str) -> list[dict]:
    """Markdown tables in a benchmark's output, each with the comment lines before it."""
    tables, notes, lines = [], [], text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i].strip()
        if line.startswith("#"):
            notes.append(line.lstrip("# ").strip())
        is_header = line.startswith("|") and i + 1 < len(lines) and re.match(r"^\|[-| :]+\|$", lines[i + 1].strip())
        if not is_header:
            i += 1
            continue
        header = [c.strip() for c in line.strip("|").split("|")]
        rows, i = [], i + 2
        while i < len(lines) and lines[i].strip().startswith("|"):
            cells = [c.strip() for c in lines[i].strip().strip("|").split("|")]
            if len(cells) == len(header):
                rows.append(cells)
            i += 1
        tables.append({"notes": notes[-3:], "header": header, "rows": rows})
        notes = []
    return tables


def _load_average() -> list[float]:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def code_version(cwd: Path) -> str:
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=cwd, capture_output=True,
                             text=True, timeout=10, check=False)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def read_history(path: Path) -> list[dict]:
    if not path.exists():
        return []
    if not path.is_file():
        raise HistoryError(f"{path}: not a regular file")
    records = []
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as e:
            raise HistoryError(f"{path}:{n}: not a JSON record ({e.msg})") from None
    return records


def append_record(path: Path, record: dict) -> None:
    """Rewrites path with one more line, atomically (temporary file + rename)."""
    old = path.read_bytes() if path.is_file() else b""
    if path.exists() and not path.is_file():
        raise HistoryError(f"{path}: not a regular file")
    folder = path.parent if str(path.parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".bench-history.", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(old)
            if old and not old.endswith(b"\n"):
                f.write(b"\n")
            f.write(json.dumps(record, sort_keys=True).encode() + b"\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def record(history: Path, command: list[str], repo: Path) -> dict:
    if not command:
        raise HistoryError("record: no command given (put it after --)")
    t0 = time.time()
    try:
        proc = subprocess.run(command, capture_output=True, text=True, check=False)
    except OSError as e:
        raise HistoryError(f"record: cannot run {command[0]}: {e.strerror}") from None
    sys.stdout.write(proc.stdout)
    sys.stderr.write(proc.stderr)
    if proc.returncode != 0:
        raise HistoryError(f"record: {command[0]} exited with {proc.returncode}; nothing recorded")
    tables = parse_tables(proc.stdout)
    if not tables:
        raise HistoryError(f"record: {command[0]} printed no table; nothing recorded")
    rec = {"bench": Path(command[0]).name, "command": command, "code_version": code_version(repo),
           "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t0)), "seconds": round(time.time() - t0, 3),
           "host": platform.node(), "cpus": os.cpu_count(), "load_average": _load_average(), "tables": tables}
    append_record(history, rec)
    return rec


def _keyed_rows(table: dict) -> dict:
    """Rows keyed by (non-numeric cells, occurrence), so reordered or added rows still match."""
    out, seen = {}, {}
    for cells in table["rows"]:
        key = tuple(c for c in cells if parse_number(c) is None)
        n = seen.get(key, 0)
        seen[key] = n + 1
        out[(key, n)] = cells
    return out


def compare(records: list[dict], threshold: float) -> tuple[str, int]:
    """Text comparing the last two records, and the count of changes beyond threshold."""
    old, new = records[-2], records[-1]
    lines = [f"# {new['bench']}: {old['code_version']} ({old['utc']}, load {old.get('load_average')}) -> "
             f"{new['code_version']} ({new['utc']}, load {new.get('load_average')}); "
             f"'!' marks new/old outside [{1 - threshold:.2f}, {1 + threshold:.2f}]"]
    flagged = 0
    for t, (ta, tb) in enumerate(zip(old["tables"], new["tables"])):
        if ta["header"] != tb["header"]:
            lines.append(f"## table {t + 1}: columns differ; not compared")
            continue
        lines.append(f"## table {t + 1}: {'; '.join(tb['notes'][-1:])}")
        ra, rb = _keyed_rows(ta), _keyed_rows(tb)
        for key, cells in rb.items():
            if key not in ra:
                continue
            parts = []
            for h, a, b in zip(tb["header"], ra[key], cells):
                va, vb = parse_number(a), parse_number(b)
                if va is None or vb is None or va == vb:
                    continue
                ratio = vb / va if va != 0 else float("inf")
                mark = "!" if abs(ratio - 1) > threshold else ""
                flagged += bool(mark)
                parts.append(f"{h} {a} -> {b} ({ratio:.3f}{mark})")
            label = " ".join(key[0]) or f"row {key[1] + 1}"
            if parts:
                lines.append(f"- {label}: " + "; ".join(parts))
    return "\n".join(lines), flagged


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bench/history.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record", help="run a benchmark and append its tables to the history")
    r.add_argument("--history", type=Path, default=DEFAULT_HISTORY)
    r.add_argument("command", nargs=argparse.REMAINDER, help="-- then the benchmark command")
    c = sub.add_parser("compare", help="the last two records of one benchmark, cell by cell")
    c.add_argument("--history", type=Path, default=DEFAULT_HISTORY)
    c.add_argument("--bench", help="benchmark name (default: the one recorded last)")
    c.add_argument("--threshold", type=float, default=0.1, help="relative change that is marked (default 0.1)")
    c.add_argument("--strict", action="store_true", help="exit 1 when any change is marked")
    args = ap.parse_args(argv)
    try:
        if args.cmd == "record":
            cmd = args.command[1:] if args.command[:1] == ["--"] else args.command
            record(args.history, cmd, Path(__file__).resolve().parent.parent)
            print(f"history: recorded in {args.history}", file=sys.stderr)
            return 0
        if not 0 < args.threshold < 10:
            raise HistoryError("--threshold must be in (0, 10)")
        recs = read_history(args.history)
        name = args.bench or (recs[-1]["bench"] if recs else None)
        same = [x for x in recs if x.get("bench") == name]
        if name is None or len(same) < 2:
            raise HistoryError(f"compare: fewer than two records of {name or 'any benchmark'} in {args.history}")
        last = same[-1]["command"]
        same = [x for x in same if x["command"] == last]
        if len(same) < 2:
            raise HistoryError(f"compare: the last command of {name} was recorded once; run it again to compare")
        text, flagged = compare(same, args.threshold)
        print(text)
        print(f"# {flagged} change(s) beyond {args.threshold:g}")
        return 1 if (args.strict and flagged) else 0
    except HistoryError as e:
        print(f"history: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
