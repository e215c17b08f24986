"""Wall time of one sweep: the local default against Dask with 2 local workers and with 1.

  .venv/bin/python bench/cluster_bench.py [--sweep scenes/cluster_bench16.json] [--repeat N] [--json FILE]

Every run starts from an empty cache, so each computes every job. Timed: the
whole command as a user runs it (`compare run SWEEP` with all cores, or
`python -m cluster dask SWEEP`: planning, submitting, collecting), not the
engine's start-up, since the engine is already running for its users. The
Dask workers are LocalCluster processes on 127.0.0.1 with 1 thread and the
resource cores=1 each, and --threads-per-job 1. The machine's load average is
printed before and after each run: figures taken on a loaded machine mean
little.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

import pathlib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "python"))
import cluster_support as ct  # noqa: E402  (the tests' helpers: compare run and python -m cluster)


def load() -> float:
    return os.getloadavg()[0]


def time_local(sweep: str, d: str) -> float:
    t = time.perf_counter()
    ct.run_local(sweep, os.path.join(d, "out"), os.path.join(d, "cache"), threads=0)
    return time.perf_counter() - t


def time_dask(sweep: str, d: str, n_workers: int) -> float:
    from distributed import LocalCluster

    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                      resources={"cores": 1}, silence_logs=50) as cl:
        t = time.perf_counter()
        p = ct.cluster_cli("dask", sweep, "--scheduler", cl.scheduler_address, "--cache", os.path.join(d, "cache"),
                           "--out", os.path.join(d, "out"), "--threads-per-job", "1", "--quiet")
        dt = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError(f"python -m cluster dask failed: {p.stderr}")
    return dt


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bench/cluster_bench.py", description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", default=str(ct.REPO / "scenes" / "cluster_bench16.json"))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args(argv)
    sweep = os.path.abspath(a.sweep)
    runs = {"local": [], "dask-2-workers": [], "dask-1-worker": []}
    for r in range(a.repeat):
        for mode in runs:
            with tempfile.TemporaryDirectory(prefix="bs-bench-") as d:
                l0 = load()
                dt = (time_local(sweep, d) if mode == "local" else
                      time_dask(sweep, d, 2 if mode == "dask-2-workers" else 1))
                runs[mode].append(dt)
                print(f"bench: run {r + 1} {mode}: {dt:.2f} s (load average {l0:.2f} before, {load():.2f} after)",
                      flush=True)
    best = {m: min(v) for m, v in runs.items()}
    res = {"sweep": sweep, "cores": os.cpu_count(), "seconds": runs, "best": best,
           "ratio_local_over_dask2": best["local"] / best["dask-2-workers"],
           "ratio_dask1_over_dask2": best["dask-1-worker"] / best["dask-2-workers"],
           "ratio_dask1_over_local": best["dask-1-worker"] / best["local"]}
    print(f"bench: best of {a.repeat}: local {best['local']:.2f} s, Dask 2 workers {best['dask-2-workers']:.2f} s, "
          f"Dask 1 worker {best['dask-1-worker']:.2f} s; local : 2 workers : 1 worker = "
          f"1 : {best['dask-2-workers'] / best['local']:.2f} : {best['dask-1-worker'] / best['local']:.2f}")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
