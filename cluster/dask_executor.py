"""Executor for Dask distributed: the plan's missing jobs as tasks on an existing scheduler.

One task per missing job, each a `compare run-job` subprocess on a worker
(jobs.run_job), holding the worker resource "cores" = threads per job, so a
worker started with `--resources cores=C` runs C // N jobs at once and never
oversubscribes its cores. The task key is "beamshaft-<cache key>": two sweeps
on one scheduler that share a reference submit the same key, and Dask runs it
once for both. Two sweeps on two schedulers meet at compare's per-key flock in
the shared cache: the second run-job waits, then finds the result.

Failures: a task whose compare exits non-zero for a reason other than bad
input is retried by Dask up to `retries` times; a worker that dies (kill -9)
takes its task back to the scheduler, which runs it on another worker (Dask's
distributed.scheduler.allowed-failures, default 3, bounds how many dead
workers one task may cost). After the tasks, `compare collect` reads every
result through compare's validation; a result that fails there is set aside
by compare, and its job is run again (up to MAX_ROUNDS rounds in all).
"""
from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import time

from . import jobs as jobs_module
from .plans import ClusterError, PlanInfo, job_label, present


def _label(job: dict) -> str:
    return job_label(job) + (f" for {job['configs'][0]}" if job.get("configs") else "")

MAX_ROUNDS = 3
TASK_PREFIX = "beamshaft-"


@dataclasses.dataclass
class Report:
    total: int = 0
    already: int = 0                  # valid in the cache before this run
    submitted: int = 0                # task submissions over all rounds
    outcomes: dict = dataclasses.field(default_factory=dict)   # key -> last outcome record
    failures: dict = dataclasses.field(default_factory=dict)   # key -> message
    rounds: int = 0
    waves: int = 1                    # plans made (a sweep with target-noise references needs 2 or 3)
    rows: int = 0
    out: str = ""
    seconds: float = 0.0

    def count(self, status: str) -> int:
        return sum(1 for o in self.outcomes.values() if o.get("status") == status)

    def merge(self, later: "Report", keys: set) -> None:
        """Adds a later wave's run (the sweep planned again after its pilot runs); keys: every job key of
        every wave's plan so far."""
        self.submitted += later.submitted
        self.rounds += later.rounds
        self.waves += later.waves
        self.outcomes.update(later.outcomes)
        self.failures.update(later.failures)
        self.total = len(keys)
        self.already = len(keys - set(self.outcomes) - set(self.failures))
        self.rows, self.out, self.seconds = later.rows, later.out, self.seconds + later.seconds

    def as_json(self) -> dict:
        d = dataclasses.asdict(self)
        d.update(ran=self.count("ran"), found=self.count("found"), failed=len(self.failures))
        return d


def _log(quiet: bool, msg: str) -> None:
    if not quiet:
        print(f"cluster: {msg}", file=sys.stderr, flush=True)


def _cores_budget(client, threads_per_job: int | None, wait_s: float) -> int:
    """Threads per job, checked against the workers' "cores" resources."""
    try:
        client.wait_for_workers(1, timeout=wait_s)
    except Exception:  # dask raises its own TimeoutError
        raise ClusterError(f"no Dask worker joined the scheduler within {wait_s:g} s") from None
    workers = client.scheduler_info(n_workers=-1)["workers"]
    cores = [w.get("resources", {}).get("cores") for w in workers.values()]
    have = [c for c in cores if c]
    if not have:
        raise ClusterError("no worker has the resource 'cores': start workers with "
                           "`dask worker SCHEDULER --nthreads C --resources cores=C`")
    n = threads_per_job or int(min(have))
    if n < 1:
        raise ClusterError(f"--threads-per-job {n}: must be at least 1")
    if max(have) < n:
        raise ClusterError(f"--threads-per-job {n}: no worker has that many cores (largest 'cores' resource: "
                           f"{max(have):g}); the tasks would wait forever")
    return n


def _collect(compare: str, info: PlanInfo, cache: str, out: str) -> None:
    """`compare collect --partial`: rows whose results are missing are left out (counted after)."""
    c = subprocess.run([compare, "collect", info.path, "--cache", cache, "--out", out, "--partial"],
                       capture_output=True, text=True)
    if c.returncode != 0:
        raise ClusterError("compare collect failed: " + (c.stderr.strip() or c.stdout.strip()).splitlines()[-1])


def run(info: PlanInfo, scheduler: str, cache: str, compare: str, out: str | None = None,
        threads_per_job: int | None = None, retries: int = 2, wait_workers_s: float = 60.0,
        quiet: bool = False, security=None, allow_commands: bool = False) -> Report:
    """security: a distributed.Security (cluster/tls.py) or None for Dask's configured default."""
    from cloudpickle import register_pickle_by_value
    from distributed import Client, as_completed

    if retries < 0:
        raise ClusterError(f"--retries {retries}: must be >= 0")
    cache = os.path.abspath(cache)
    out = os.path.abspath(out or os.path.join("out", info.name))
    register_pickle_by_value(jobs_module)  # workers need not have this repository
    t0 = time.time()
    rep = Report(total=len(info.jobs), out=out)
    todo = list(info.missing)
    rep.already = rep.total - len(todo)
    try:
        client = Client(scheduler, timeout=wait_workers_s, security=security)
    except Exception as e:  # OSError, TimeoutError, ValueError for a bad address
        raise ClusterError(f"--scheduler {scheduler}: cannot connect: {e}") from None
    with client:
        if scheduler.startswith("tcp://"):
            _log(quiet, "note: tcp:// is unencrypted and unauthenticated: whoever reaches the scheduler runs code "
                        "as the workers' user; on anything but a private network use TLS (docs/distributed.md)")
        n = _cores_budget(client, threads_per_job, wait_workers_s) if todo else threads_per_job or 1
        _log(quiet, f"{rep.total} jobs, {rep.already} already in the cache {cache}, {len(todo)} to run on "
                    f"{scheduler} with {n} threads each")

        def missing() -> list[int]:
            have = present(info, cache, compare)
            return [i for i, job in enumerate(info.jobs) if not have[i] and job["key"] not in rep.failures]

        for rnd in range(MAX_ROUNDS):
            rep.rounds = rnd + 1
            if todo:
                _run_round(client, as_completed, info, todo, cache, compare, n, retries, rnd, rep, quiet,
                           allow_commands)
            todo = missing()  # reported done but absent: runs again
            if not todo:
                _collect(compare, info, cache, out)
                todo = missing()  # collect validates every result and sets a bad one aside
                if not todo:
                    break
                _log(quiet, f"compare collect set {len(todo)} results aside as unusable; running them again")
            else:
                _log(quiet, f"{len(todo)} results missing after round {rnd + 1}; running them again")
        if todo:
            for i in todo:
                rep.failures[info.jobs[i]["key"]] = f"still missing after {MAX_ROUNDS} rounds"
            _collect(compare, info, cache, out)
    rep.rows = _count_rows(out)
    if not rep.failures and rep.rows != len(info.plan["rows"]):
        raise ClusterError(f"compare collect wrote {rep.rows} of {len(info.plan['rows'])} rows with every result "
                           f"present: inconsistent cache {cache}")
    rep.seconds = time.time() - t0
    return rep


def _run_round(client, as_completed, info: PlanInfo, todo: list[int], cache: str, compare: str, n: int,
               retries: int, rnd: int, rep: Report, quiet: bool, allow_commands: bool = False) -> None:
    # A rerun round gets fresh task keys: the first round's key may still be held (with its
    # finished result) by this or another client, and Dask would hand that back instead of running.
    suffix = "" if rnd == 0 else f"-round{rnd + 1}"
    cwd = os.getcwd()
    futures = {}
    fn = jobs_module.task()
    for i in todo:
        job = info.jobs[i]
        f = client.submit(fn, compare, info.path, job["key"], cache, n, cwd, allow_commands,
                          key=TASK_PREFIX + job["key"] + suffix, resources={"cores": n}, retries=retries)
        futures[f] = i
    rep.submitted += len(futures)
    done = 0
    start = time.time()
    try:
        for f in as_completed(futures):
            i = futures[f]
            job = info.jobs[i]
            done += 1
            if f.status != "finished":  # "error" after the retries, or "cancelled" by force elsewhere
                why = f.exception() if f.status == "error" else f.status
                rep.failures[job["key"]] = f"{type(why).__name__}: {why}" if f.status == "error" else why
                rep.outcomes[job["key"]] = {"key": job["key"], "status": "failed"}
                _log(quiet, f"[{done}/{len(futures)}] FAILED {_label(job)}: {rep.failures[job['key']]}")
                continue
            o = f.result()
            rep.outcomes[job["key"]] = o
            if o["status"] == "failed":
                rep.failures[job["key"]] = o.get("error", "failed")
            t = time.time() - start
            _log(quiet, f"[{done}/{len(futures)}] {o['status']} {_label(job)} ({o.get('seconds', 0):.1f} s on "
                        f"{o.get('worker', '?')}); elapsed {t:.0f} s, ETA {t / done * (len(futures) - done):.0f} s")
    except KeyboardInterrupt:
        client.cancel(list(futures))  # without force: a task another client also wants keeps running
        raise
    finally:
        for f in futures:
            f.release()


def _count_rows(out: str) -> int:
    import json
    try:
        with open(os.path.join(out, "results.json"), encoding="utf-8") as fh:
            return len(json.load(fh)["rows"])
    except (OSError, ValueError, KeyError):
        return 0
