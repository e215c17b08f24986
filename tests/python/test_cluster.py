"""compare's jobs on a real Dask distributed engine (issue 9, docs/distributed.md).

A LocalCluster of 2 worker processes on 127.0.0.1 (Nanny-managed, 1 thread
and resource cores=1 each) runs scenes/cluster_small.json through
`python -m cluster dask`. Its results table must equal the in-process
`compare run` table bit for bit in every column except the measured times
(wall_time_s, preprocess_s, reference_time_s), which differ between any two
runs. Then: a worker killed with SIGKILL mid-job, corrupted cache files, and
two concurrent sweeps sharing references, on one scheduler and on two.
"""
from __future__ import annotations

import json
import os
import random
import shutil
import signal
import sys
import threading
import time

import distributed  # required by requirements.txt (pinned in constraints.txt): a missing install fails here, it does not skip
import psutil  # a dependency of distributed
import pytest

from conftest_tools import REPO

sys.path.insert(0, str(REPO))
import cluster_support as ct  # noqa: E402

SHARE_SWEEP = REPO / "scenes" / "cluster_share.json"


@pytest.fixture(scope="module")
def compare_bin():
    b = ct.compare_binary()
    if not os.access(b, os.X_OK):
        pytest.fail(f"compare binary {b} is not built (BS_BUILD_DIR={os.environ.get('BS_BUILD_DIR')})")
    return b


@pytest.fixture(scope="module")
def local(compare_bin, tmp_path_factory):
    """The local default: compare run, in-process, its own cache. Returns its output folder."""
    d = tmp_path_factory.mktemp("local")
    ct.run_local(str(ct.SMALL_SWEEP), str(d / "out"), str(d / "cache"))
    return d / "out"


def make_cluster(n_workers: int):
    # No dashboard; the scheduler's HTTP server (health, metrics) on a free loopback port, not :8787.
    return distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                    dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                    resources={"cores": 1}, silence_logs=50)


@pytest.fixture(scope="module")
def cluster(compare_bin):
    with make_cluster(2) as c, distributed.Client(c) as client:
        yield c
        client.wait_for_workers(2, timeout=60)


def dask_args(cluster, sweep, cache, out, summary, *extra):
    return ("dask", str(sweep), "--scheduler", cluster.scheduler_address, "--cache", str(cache), "--out", str(out),
            "--summary", str(summary), "--retries", "1", "--quiet", *extra)


def finish(p, what="cluster dask"):
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, f"{what} failed ({p.returncode}):\n{out}\n{err}"


def run_dask(cluster, sweep, d, name="dask", cache=None):
    out, summary = d / f"{name}_out", d / f"{name}_summary.json"
    p = ct.cluster_cli(*dask_args(cluster, sweep, cache or d / "cache", out, summary), timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    return out, json.loads(summary.read_text())


def assert_same_table(out, local):
    a, b = ct.load_table(str(out)), ct.load_table(str(local))
    assert a["columns"] == b["columns"]
    assert len(a["rows"]) == len(b["rows"]) > 0
    assert ct.without_timing(a) == ct.without_timing(b)  # parsed doubles compared with ==: bit for bit
    assert ct.csv_without_timing(str(out)) == ct.csv_without_timing(str(local))


def plan_of(summary_out_cache) -> dict:
    plans = sorted((summary_out_cache / "plans").glob("*.json"))
    assert len(plans) == 1, plans
    return json.loads(plans[0].read_text())


@pytest.fixture(scope="module")
def first_run(cluster, tmp_path_factory):
    """The small sweep run once on the cluster into a fresh cache: (output folder, summary, cache)."""
    d = tmp_path_factory.mktemp("first")
    out, summary = run_dask(cluster, ct.SMALL_SWEEP, d)
    return out, summary, d / "cache"


def copy_cache(first_run, tmp_path):
    cache = tmp_path / "cache"
    shutil.copytree(first_run[2], cache)
    return cache


def test_dask_table_equals_local_run(cluster, local, first_run, tmp_path):
    out, summary, cache = first_run
    assert_same_table(out, local)
    assert summary["already"] == 0 and summary["ran"] == summary["total"] == 10 and not summary["failures"]
    # Again on the same cache: nothing is submitted, the table is the same.
    out2, summary2 = run_dask(cluster, ct.SMALL_SWEEP, tmp_path, cache=cache)
    assert summary2["already"] == summary2["total"] and summary2["submitted"] == 0
    assert_same_table(out2, local)


def test_corrupted_and_partial_results_are_recomputed(cluster, local, first_run, tmp_path):
    """A truncated file, random bytes, a valid file under another key's name and a leftover temporary
    file are never taken as results: compare's validation sets them aside and the executor reruns them.
    The plan file is given (not the sweep): `compare status` judges the cache up front, so all four
    run in the first round (a file test would have taken three of them as present)."""
    cache = copy_cache(first_run, tmp_path)
    plan = plan_of(cache)
    keys = [j["key"] for j in plan["jobs"]]
    truncated, garbage, swapped, deleted = keys[0], keys[1], keys[3], keys[4]
    path = {k: cache / f"{k}.exr" for k in keys}
    data = path[truncated].read_bytes()
    path[truncated].write_bytes(data[: len(data) // 2])
    path[garbage].write_bytes(random.Random(5).randbytes(len(path[garbage].read_bytes())))
    shutil.copyfile(path[keys[2]], path[swapped])  # a complete, valid EXR, of another job
    partial = path[deleted].read_bytes()[:200]
    path[deleted].unlink()
    (cache / f"{deleted}.tmp-99999.exr").write_bytes(partial)  # what a write killed mid-way leaves
    plan_file = next((cache / "plans").glob("*.json"))
    out2, summary = run_dask(cluster, plan_file, tmp_path, name="healed", cache=cache)
    assert_same_table(out2, local)
    for k in (truncated, garbage, swapped):
        assert (cache / f"{k}.exr.bad").is_file(), f"{k}: not set aside"
    rerun = {k for k, o in summary["outcomes"].items() if o["status"] == "ran"}
    assert rerun == {truncated, garbage, swapped, deleted}
    assert summary["rounds"] == 1  # compare's validation found all four before the first round


def test_bit_rot_in_pixel_data_is_detected(cluster, local, first_run, tmp_path):
    cache = copy_cache(first_run, tmp_path)
    key = plan_of(cache)["jobs"][9]["key"]  # psi "proposed" of configuration 1 (deterministic)
    p = cache / f"{key}.exr"
    b = bytearray(p.read_bytes())
    b[len(b) - 100] ^= 0xFF  # inside the last compressed scanline block
    p.write_bytes(bytes(b))
    out, summary = run_dask(cluster, ct.SMALL_SWEEP, tmp_path, cache=cache)
    assert summary["outcomes"].get(key, {}).get("status") == "ran"
    assert_same_table(out, local)


FLAKY = """#!/bin/bash
# compare, except that run-job fails its first FAILS calls per key with exit status CODE.
if [ "$1" = run-job ]; then
  key=""; prev=""
  for a in "$@"; do [ "$prev" = --key ] && key="$a"; prev="$a"; done
  n=$(cat "COUNTS/$key" 2>/dev/null || echo 0); echo $((n + 1)) > "COUNTS/$key"
  if [ "$n" -lt FAILS ]; then echo "compare: error: injected failure $((n + 1))" >&2; exit CODE; fi
fi
exec REAL "$@"
"""


def flaky_compare(tmp_path, fails: int, code: int) -> tuple:
    counts = tmp_path / "counts"
    counts.mkdir()
    w = tmp_path / "flaky-compare"
    w.write_text(FLAKY.replace("COUNTS", str(counts)).replace("FAILS", str(fails)).replace("CODE", str(code))
                 .replace("REAL", ct.compare_binary()))
    w.chmod(0o755)
    return str(w), counts


@pytest.mark.parametrize("retries, fails, code, ok", [(1, 1, 1, True), (1, 2, 1, False), (2, 1, 2, False)])
def test_failed_jobs_are_retried_a_bounded_number_of_times(cluster, local, first_run, tmp_path, retries, fails,
                                                            code, ok):
    """exit 1 (the method failed) is retried up to --retries times; exit 2 (bad input) is not retried."""
    cache = copy_cache(first_run, tmp_path)
    jobs = plan_of(cache)["jobs"]
    for j in jobs[5:7]:
        (cache / f"{j['key']}.exr").unlink()
    wrapper, counts = flaky_compare(tmp_path, fails, code)
    p = ct.cluster_cli("dask", str(ct.SMALL_SWEEP), "--scheduler", cluster.scheduler_address, "--cache", str(cache),
                       "--out", str(tmp_path / "out"), "--summary", str(tmp_path / "s.json"), "--retries",
                       str(retries), "--compare", wrapper, timeout=300)
    summary = json.loads((tmp_path / "s.json").read_text())
    calls = {f.name: int(f.read_text()) for f in counts.iterdir()}
    keys = {j["key"] for j in jobs[5:7]}
    if ok:
        assert p.returncode == 0, p.stderr
        assert calls == {k: fails + 1 for k in keys}
        assert_same_table(tmp_path / "out", local)
    else:
        assert p.returncode == 1 and set(summary["failures"]) == keys and "injected failure" in p.stderr
        assert calls == {k: (1 if code == 2 else retries + 1) for k in keys}
        table = ct.load_table(str(tmp_path / "out"))
        # left out: configuration 1's two image rows (their reference is job 5)
        assert len(table["rows"]) == len(ct.load_table(str(local))["rows"]) - 2


def compare_children(cache) -> list:
    procs = []
    for pr in psutil.process_iter(["pid", "cmdline", "status"]):
        cmd = pr.info["cmdline"] or []
        if "run-job" in cmd and str(cache) in cmd and pr.info["status"] != psutil.STATUS_ZOMBIE:
            procs.append(pr)
    return procs


def test_worker_killed_mid_job_loses_only_that_job(cluster, local, first_run, tmp_path):
    cache = copy_cache(first_run, tmp_path)
    jobs = plan_of(cache)["jobs"][:5]  # configuration 0 runs again
    for j in jobs:
        (cache / f"{j['key']}.exr").unlink()
    references = {j["key"] for j in jobs if j["role"] == "reference"}  # the longest jobs: kill one of them
    with distributed.Client(cluster) as client:
        worker_pids = set(client.run(os.getpid).values())
    p = ct.cluster_cli_start(*dask_args(cluster, ct.SMALL_SWEEP, cache, tmp_path / "out", tmp_path / "s.json"))
    victim = child = key = None
    deadline = time.time() + 120
    while victim is None and time.time() < deadline and p.poll() is None:
        for pr in compare_children(cache):
            try:
                cmd = pr.info["cmdline"]
                k = cmd[cmd.index("--key") + 1]
                if k in references and pr.ppid() in worker_pids and pr.status() != psutil.STATUS_ZOMBIE:
                    victim, child, key = pr.ppid(), pr, k
                    os.kill(victim, signal.SIGKILL)
                    break
            except psutil.NoSuchProcess:
                pass
        time.sleep(0.005)
    assert victim is not None, "no reference job was seen running on a worker"
    finish(p)
    assert_same_table(tmp_path / "out", local)
    summary = json.loads((tmp_path / "s.json").read_text())
    # Rerun on another (or the restarted) worker: computed there, or found if the write had just finished.
    assert summary["outcomes"][key]["status"] in ("ran", "found")
    assert not summary["outcomes"][key]["worker"].endswith(f":{victim}")
    assert not summary["failures"]
    # Its compare died with the worker (PR_SET_PDEATHSIG) instead of finishing as an orphan; no lock is held.
    try:
        assert child.status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        pass
    import fcntl
    for lock in cache.glob("*.lock"):
        with open(lock) as fh:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)  # raises if still held


class WriteWatcher:
    """Counts cache writes independently of compare's own report: every atomic write is a new inode
    renamed into place, so a result written twice shows two (inode, mtime) pairs under one name
    (not ctime: collect hard-links results into its output folder, which changes ctime)."""

    def __init__(self, cache):
        self.cache, self.seen, self._stop = cache, {}, threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self._stop.is_set():
            self._scan()
            time.sleep(0.01)

    def _scan(self):
        try:
            names = [n for n in os.listdir(self.cache) if n.endswith(".exr") and ".tmp-" not in n]
        except FileNotFoundError:
            return
        for n in names:
            try:
                st = os.stat(os.path.join(self.cache, n))
            except FileNotFoundError:
                continue
            self.seen.setdefault(n[:-4], set()).add((st.st_ino, st.st_mtime_ns))

    def __enter__(self):
        self._t.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._t.join()
        self._scan()


def both_sweeps(cluster_a, cluster_b, tmp_path):
    cache = tmp_path / "cache"
    with WriteWatcher(cache) as w:
        pa = ct.cluster_cli_start(*dask_args(cluster_a, ct.SMALL_SWEEP, cache, tmp_path / "a", tmp_path / "a.json"))
        pb = ct.cluster_cli_start(*dask_args(cluster_b, SHARE_SWEEP, cache, tmp_path / "b", tmp_path / "b.json"))
        finish(pa, "sweep a")
        finish(pb, "sweep b")
    sa, sb = (json.loads((tmp_path / f"{n}.json").read_text()) for n in "ab")
    plans = {p["sweep"]["name"]: p for p in (json.loads(f.read_text()) for f in (cache / "plans").glob("*.json"))}
    keys_a, keys_b = ({j["key"] for j in plans[n]["jobs"]} for n in ("cluster-small", "cluster-share"))
    shared = keys_a & keys_b
    assert len(shared) == 4 and len(keys_a | keys_b) == 14
    ran = {}  # key -> distinct executions that computed it
    for s in (sa, sb):
        for k, o in s["outcomes"].items():
            if o["status"] == "ran":
                ran.setdefault(k, set()).add(o["invocation"])
    assert {k: len(v) for k, v in ran.items()} == {k: 1 for k in keys_a | keys_b}
    assert {k: len(v) for k, v in w.seen.items()} == {k: 1 for k in keys_a | keys_b}
    # A shared job both sweeps submitted: one task for both (same invocation), or one found the other's result.
    contested = [k for k in shared if k in sa["outcomes"] and k in sb["outcomes"]]
    for k in contested:
        oa, ob = sa["outcomes"][k], sb["outcomes"][k]
        assert oa["invocation"] == ob["invocation"] or "found" in (oa["status"], ob["status"]), (oa, ob)
    return sa, sb, contested, tmp_path / "a"


def test_two_sweeps_on_one_scheduler_compute_each_reference_once(cluster, local, tmp_path):
    sa, sb, contested, out_a = both_sweeps(cluster, cluster, tmp_path)
    assert_same_table(out_a, local)
    print(f"shared references submitted by both sweeps: {len(contested)} of 4")


def test_two_sweeps_on_two_schedulers_compute_each_reference_once(cluster, local, tmp_path):
    with make_cluster(1) as other:
        sa, sb, contested, out_a = both_sweeps(cluster, other, tmp_path)
    assert_same_table(out_a, local)
    print(f"shared references submitted by both sweeps: {len(contested)} of 4")


def test_target_noise_references_are_planned_again_after_their_pilots(cluster, tmp_path):
    """A reference with a target noise needs its pilot run before its budget is known: the executor runs
    the pilots, plans the sweep again and runs the rest, and the table equals compare run's."""
    sweep = REPO / "scenes" / "cluster_target.json"
    local_out = tmp_path / "local"
    ct.run_local(str(sweep), str(local_out), str(tmp_path / "local_cache"))
    out, summary = run_dask(cluster, sweep, tmp_path)
    assert summary["waves"] == 2 and not summary["failures"]
    assert_same_table(out, local_out)


def test_bad_engine_input_fails_fast_with_one_line(cluster, tmp_path):
    t = time.time()
    p = ct.cluster_cli("dask", str(ct.SMALL_SWEEP), "--scheduler", "tcp://127.0.0.1:9", "--cache", str(tmp_path),
                       "--wait-workers", "2", timeout=60)
    assert p.returncode == 2 and "cannot connect" in p.stderr and time.time() - t < 30
    p = ct.cluster_cli("dask", str(ct.SMALL_SWEEP), "--scheduler", cluster.scheduler_address, "--cache",
                       str(tmp_path), "--threads-per-job", "4", timeout=60)
    assert p.returncode == 2 and "no worker has that many cores" in p.stderr, p.stderr
    assert not list(tmp_path.glob("*.exr"))
