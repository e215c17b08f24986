"""python -m cluster {dask,slurm} PLAN_OR_SWEEP ... (docs/distributed.md).

Exit status: 0 every result present and collected; 1 some jobs failed (the
results table then holds the rows that could be computed); 2 bad input or a
step that could not start (one line on stderr, before any work); 130
interrupted.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from . import plans
from .plans import ClusterError


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("plan", help="plan file from `compare plan`, or a sweep file (planned now, into <cache>/plans/)")
    p.add_argument("--cache", default=os.environ.get("BEAMSHAFT_CACHE", "out/cache"),
                   help="result cache on storage every worker sees (env BEAMSHAFT_CACHE; default out/cache)")
    p.add_argument("--compare", help="compare binary, at a path every worker sees (default: env BS_COMPARE, "
                                     "$BS_BUILD_DIR/compare/compare, build/compare/compare, PATH)")
    p.add_argument("--plan-out", help="where to write the plan when given a sweep (default <cache>/plans/NAME-HASH.json)")
    p.add_argument("--threads-per-job", type=int, help="threads of one job, = Dask resource 'cores' it holds "
                                                       "(dask default: the smallest 'cores' of the workers; slurm: 1)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--allow-commands", action="store_true",
                   help="run the sweep's outside-method commands (a sweep file with commands is code: read it first)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cluster", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="engine", required=True)
    d = sub.add_parser("dask", help="run the missing jobs on a Dask distributed scheduler, then collect")
    _common(d)
    d.add_argument("--scheduler", required=True, help="scheduler address, e.g. tls://10.0.0.5:8786 (or tcp:// on a "
                                                      "private network: docs/distributed.md, trust model)")
    d.add_argument("--tls-ca-file", metavar="PEM", help="TLS: the cluster's CA certificate(s); needs --tls-cert")
    d.add_argument("--tls-cert", metavar="PEM", help="TLS: this client's certificate, signed by that CA")
    d.add_argument("--tls-key", metavar="PEM", help="TLS: its private key (unless it is in the --tls-cert file)")
    d.add_argument("--out", dest="results", help="output folder of `compare collect` (default out/<sweep name>)")
    d.add_argument("--retries", type=int, default=2, help="retries of a failed job (default 2)")
    d.add_argument("--wait-workers", type=float, default=60.0, help="seconds to wait for a first worker (default 60)")
    d.add_argument("--summary", help="write the run's outcome record (JSON) here")
    s = sub.add_parser("slurm", help="write a Slurm job-array script, one array task per missing job")
    _common(s)
    s.add_argument("--out", dest="script", required=True, metavar="JOB.sh", help="script to write")
    s.add_argument("--results", help="output folder named in the script's collect line (default out/<sweep name>)")
    s.add_argument("--max-parallel", type=int, help="array throttle: at most this many tasks at once (%%N)")
    s.add_argument("--partition")
    s.add_argument("--time", dest="time_limit", help="time limit of one task, Slurm syntax (e.g. 04:00:00)")
    s.add_argument("--mem", help="memory of one task, Slurm syntax (e.g. 8G)")
    s.add_argument("--sbatch", action="append", default=[], metavar="OPTION",
                   help="extra #SBATCH option, repeatable (e.g. --sbatch=--account=render)")
    s.add_argument("--log-dir", help="folder of the tasks' logs (default slurm-logs/ beside the script)")
    a = ap.parse_args(argv)
    try:
        if a.engine == "dask":  # checked before planning: a bad option costs nothing
            from . import tls
            security, scheduler = tls.security(a.scheduler, a.tls_ca_file, a.tls_cert, a.tls_key)
        compare = plans.find_compare(a.compare)
        info = plans.prepare(a.plan, a.cache, compare, a.plan_out)
        cache = os.path.abspath(a.cache)
        out = a.results or os.path.join("out", info.name)
        cmds = plans.outside_commands(info)
        if cmds and not a.allow_commands:
            raise ClusterError("this sweep runs programs (outside methods):\n  " + "\n  ".join(cmds) +
                               "\nA sweep file with commands is code: read it, then pass --allow-commands")
        if cmds:
            print("cluster: --allow-commands: this sweep runs these programs:\n  " + "\n  ".join(cmds), file=sys.stderr)
        if a.engine == "slurm":
            from . import slurm
            if not info.missing:
                print(f"cluster: all {len(info.jobs)} results are in the cache {cache}; nothing to submit. Collect "
                      f"with: {slurm.collect_command(compare, info, cache, os.path.abspath(out))}")
                return 0
            if info.plan.get("pending_references", 0):
                print(f"cluster: note: {info.plan['pending_references']} references have a target noise and wait "
                      "for their pilot runs (in this array): when it is done, generate the script again and submit "
                      "the next array", file=sys.stderr)
            collect = slurm.write(info, cache, compare, a.script, out, log_dir=a.log_dir,
                                  threads=a.threads_per_job or 1, max_parallel=a.max_parallel,
                                  partition=a.partition, time_limit=a.time_limit, mem=a.mem, extra=a.sbatch,
                                  allow_commands=a.allow_commands)
            print(f"cluster: {a.script}: {len(info.missing)} array tasks (of {len(info.jobs)} jobs in {info.path}); "
                  f"submit with `sbatch {a.script}`, then collect with: {collect}")
            return 0
        from . import dask_executor
        rep = dask_executor.run(info, scheduler, cache, compare, out, a.threads_per_job, a.retries,
                                a.wait_workers, a.quiet, security, a.allow_commands)
        keys = {j["key"] for j in info.jobs}
        # References with a target noise wait for their pilot runs, and chunked ones whose merged noise is
        # still above the target for more chunks: plan the sweep again (at most 9 waves, as compare run
        # does) once those are in the cache.
        while info.plan.get("pending_references", 0) and info.validated and not rep.failures and rep.waves < 9:
            print(f"cluster: {info.plan['pending_references']} references had their pilot runs or chunks; planning again",
                  file=sys.stderr)
            info = plans.prepare(a.plan, a.cache, compare, a.plan_out)
            keys |= {j["key"] for j in info.jobs}
            rep.merge(dask_executor.run(info, scheduler, cache, compare, out, a.threads_per_job, a.retries,
                                        a.wait_workers, a.quiet, security, a.allow_commands), keys)
        if info.plan.get("pending_references", 0):
            hint = "" if info.validated else ": give the sweep file, not a plan, to plan again"
            print(f"cluster: warning: {info.plan['pending_references']} references still wait for their pilot "
                  f"runs or chunks; their rows are left out{hint}", file=sys.stderr)
    except ClusterError as e:
        print(f"cluster: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("cluster: interrupted; results already in the cache stay: the same command continues", file=sys.stderr)
        return 130
    if a.summary:
        with open(a.summary, "w", encoding="utf-8") as f:
            json.dump(rep.as_json(), f, indent=1)
    print(f"cluster: {rep.rows} rows in {rep.out}; {rep.total} jobs: {rep.already} were in the cache, "
          f"{rep.count('ran')} ran, {rep.count('found')} found computed by another sweep, {len(rep.failures)} failed "
          f"({rep.seconds:.1f} s)")
    for key, msg in rep.failures.items():
        print(f"cluster: FAILED {key}: {msg}", file=sys.stderr)
    return 1 if rep.failures else 0


if __name__ == "__main__":
    sys.exit(main())
