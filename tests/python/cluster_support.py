"""Helpers shared by tests/python/test_cluster*.py and bench/cluster_bench.py (not used by the executors)."""
from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[2]
SMALL_SWEEP = REPO / "scenes" / "cluster_small.json"
# Columns that hold measured times, and how they were measured (how many timed repeats fit depends on
# the load): they differ between any two runs, local or not.
TIMING_COLUMNS = ("wall_time_s", "preprocess_s", "reference_time_s", "timing_repeats", "timing")


def compare_binary() -> str:
    build = pathlib.Path(os.environ.get("BS_BUILD_DIR", REPO / "build"))
    return str(build / "compare" / "compare")


def run_local(sweep: str, out: str, cache: str, threads: int = 0) -> dict:
    """`compare run` (the in-process local default); returns the results table."""
    p = subprocess.run([compare_binary(), "run", sweep, "--out", out, "--cache", cache, "--threads", str(threads),
                        "--quiet"], capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"compare run {sweep} failed: {p.stderr}")
    return load_table(out)


def load_table(out: str) -> dict:
    with open(os.path.join(out, "results.json"), encoding="utf-8") as f:
        return json.load(f)


def without_timing(table: dict) -> list[dict]:
    """The rows minus the measured-time columns, in table order (floats compare bit for bit)."""
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in table["rows"]]


def csv_without_timing(out: str) -> list[list[str]]:
    """results.csv as text cells minus the timing columns (a cell-for-cell text comparison)."""
    with open(os.path.join(out, "results.csv"), encoding="utf-8") as f:
        lines = [ln.rstrip("\n") for ln in f]
    header = lines[0].split(",")  # the header has no quoted cells
    keep = [i for i, h in enumerate(header) if h not in TIMING_COLUMNS]
    import csv
    rows = list(csv.reader(lines))
    return [[r[i] for i in keep] for r in rows]


def _env() -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    e.setdefault("BS_COMPARE", compare_binary())
    return e


def cluster_cli(*args: str, **kw) -> subprocess.CompletedProcess:
    """python -m cluster ARGS from the repository root, to completion."""
    return subprocess.run([sys.executable, "-m", "cluster", *args], cwd=str(REPO), env=_env(), capture_output=True,
                          text=True, **kw)


def cluster_cli_start(*args: str) -> subprocess.Popen:
    """python -m cluster ARGS, started in the background (output in .communicate())."""
    return subprocess.Popen([sys.executable, "-m", "cluster", *args], cwd=str(REPO), env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
