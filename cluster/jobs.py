"""The worker side: one job = one `compare run-job` subprocess.

This module is shipped to the Dask scheduler and workers by value
(cloudpickle, see task()), so a worker needs only Python, dask/distributed
and the compare binary on the shared file system, not this repository. Keep
it to the standard library.

Outcomes: compare prints "compare: ran <label> -> <file>" when it computed
the result and "compare: found ..." when a valid result was already there
(checked under the key's lock, so a job another sweep computed meanwhile is
found, not redone). Exit status 2 is bad input (e.g. a plan the binary cannot
read): retrying cannot help, so it is returned as a permanent failure. Any
other failure (exit 1: the method failed; 130: interrupted; killed by a
signal) raises JobFailed, which Dask retries up to the submission's bound.

The child gets PR_SET_PDEATHSIG = SIGKILL: if the worker dies (kill -9), the
compare process dies with it, which drops its flock on <key>.lock and leaves
at most a temporary file (<key>.tmp-<pid>.exr) that is never taken as a
result, so the rerun of the job elsewhere starts at once and alone.
"""
from __future__ import annotations

import ctypes
import os
import signal
import socket
import subprocess
import time
import uuid

EXIT_BAD_INPUT = 2
_PR_SET_PDEATHSIG = 1


class JobFailed(RuntimeError):
    """A retryable failure of one job."""


def _die_with_parent(parent_pid: int):
    try:  # resolved in the parent: the child between fork and exec should do next to nothing
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # not Linux: the job still runs, an orphan may finish it
        prctl = None

    def preexec():
        if prctl is not None:
            prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        if os.getppid() != parent_pid:  # the parent died before prctl took effect
            os._exit(1)
    return preexec


def task():
    """run_job as a local function: Dask's pickle.dumps fails on it and falls back to
    cloudpickle, which ships this module by value (it is registered so), so neither
    the scheduler nor the workers need to import `cluster`."""
    def beamshaft_run_job(*args):
        return run_job(*args)
    return beamshaft_run_job


def run_job(compare: str, plan: str, key: str, cache: str, threads: int, cwd: str | None = None,
            allow_commands: bool = False) -> dict:
    """Runs job `key` of `plan` into `cache` with `threads` threads; returns its outcome record.
    allow_commands: the user's --allow-commands, passed on (a sweep's outside methods are code)."""
    cmd = [compare, "run-job", plan, "--key", key, "--cache", cache, "--threads", str(threads), "--quiet"]
    if allow_commands:
        cmd.append("--allow-commands")
    t0 = time.time()
    where = f"{socket.gethostname()}:{os.getpid()}"
    p = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=_die_with_parent(os.getpid()),
                       cwd=cwd if cwd and os.path.isdir(cwd) else None)
    record = {"key": key, "seconds": time.time() - t0, "worker": where, "invocation": uuid.uuid4().hex,
              "returncode": p.returncode}
    if p.returncode == 0:
        out = p.stdout.strip().splitlines()
        last = out[-1] if out else ""
        record["status"] = "ran" if last.startswith("compare: ran ") else "found" if last.startswith(
            "compare: found ") else "unknown"
        return record
    tail = "\n".join((p.stderr.strip() or p.stdout.strip()).splitlines()[-5:])
    if p.returncode == EXIT_BAD_INPUT:
        record.update(status="failed", permanent=True, error=tail)
        return record
    how = f"killed by signal {-p.returncode}" if p.returncode < 0 else f"exit {p.returncode}"
    raise JobFailed(f"compare run-job --key {key} on {where}: {how}: {tail}")
