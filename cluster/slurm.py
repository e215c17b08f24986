"""A Slurm job-array script from a plan: one array task per job missing from the cache.

The array task id IS the job's index in the plan, so each task's whole work
is `compare run-job PLAN --index $SLURM_ARRAY_TASK_ID`, and the array lists
only the missing indices ("--array=0-3,7,12"). compare takes the key's flock
and checks the cache under it, so a task whose result appeared meanwhile (an
earlier array, another sweep) is a no-op, and a corrupted or partial result
file is set aside and recomputed. Slurm does not retry a failed task: rerun
by generating the script again (it lists what is still missing).

Nothing reaches the script unchecked: a shell word is shlex-quoted, and every
value in a comment or an #SBATCH line (the sweep name, the paths in the
collect line, the options) is refused if it has a control character, since a
newline there would end the comment and start a command. #SBATCH values are
parsed by sbatch, not bash, so they are held to a plain character set.
"""
from __future__ import annotations

import datetime
import os
import re
import shlex

from .plans import ClusterError, PlanInfo, printable

# Characters of an #SBATCH value (partition, time, memory, the log folder): sbatch splits its lines at
# blanks and reads quotes and `%` patterns its own way, so nothing beyond these is passed on.
SBATCH_VALUE = re.compile(r"[A-Za-z0-9_.,:=@+/-]+")


def sbatch_value(what: str, v: str) -> str:
    if not SBATCH_VALUE.fullmatch(v):
        raise ClusterError(f"{what} {v!r}: only letters, digits and _.,:=@+/- can go into an #SBATCH line")
    return v


def array_spec(indices: list[int]) -> str:
    """Sorted indices as Slurm ranges: [0, 1, 2, 5, 7, 8] -> "0-2,5,7-8"."""
    parts = []
    xs = sorted(set(indices))
    i = 0
    while i < len(xs):
        j = i
        while j + 1 < len(xs) and xs[j + 1] == xs[j] + 1:
            j += 1
        parts.append(str(xs[i]) if i == j else f"{xs[i]}-{xs[j]}")
        i = j + 1
    return ",".join(parts)


def collect_command(compare: str, info: PlanInfo, cache: str, out: str) -> str:
    return " ".join(shlex.quote(a) for a in [compare, "collect", info.path, "--cache", cache, "--out", out])


def script(info: PlanInfo, cache: str, compare: str, out: str, log_dir: str, threads: int = 1,
           max_parallel: int | None = None, partition: str | None = None, time_limit: str | None = None,
           mem: str | None = None, extra: list[str] | None = None, allow_commands: bool = False) -> str:
    if not info.missing:
        raise ClusterError(f"nothing to run: all {len(info.jobs)} results of the plan are in the cache {cache}")
    if threads < 1:
        raise ClusterError(f"--threads-per-job {threads}: must be at least 1")
    if max_parallel is not None and max_parallel < 1:
        raise ClusterError(f"--max-parallel {max_parallel}: must be at least 1")
    q = shlex.quote
    printable("sweep name", info.name)
    for what, path in (("compare binary", compare), ("plan", info.path), ("cache", cache), ("--results", out),
                       ("working directory", os.getcwd())):
        printable(what, path)  # in the comments (the collect line) or shell words: a newline has no place
    sbatch_value("--log-dir", log_dir)
    extra = [printable("--sbatch", e) for e in extra or []]
    for e in extra:
        if not e.startswith("-"):
            raise ClusterError(f"--sbatch {e!r}: must be an sbatch option (-X or --name=value)")
    name = "bs-" + "".join(c if c.isascii() and c.isalnum() or c in "-_." else "_" for c in info.name)
    array = array_spec(info.missing) + (f"%{max_parallel}" if max_parallel else "")
    collect = collect_command(compare, info, cache, out)
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    lines = [
        "#!/bin/bash",
        f"# beamshaft sweep \"{info.name}\" as a Slurm job array (python -m cluster slurm, {now}).",
        f"# {len(info.missing)} array tasks, one per job whose result was missing from the cache when this was",
        f"# generated ({len(info.missing)} of the plan's {len(info.jobs)} jobs). The array task id is the job's index in",
        "# the plan; relative paths in the plan resolve against the folder it was generated in.",
        "#",
        "# Submit:   sbatch THIS_SCRIPT                  -> \"Submitted batch job JOBID\"",
        "# Collect:  sbatch --dependency=afterany:JOBID --wrap " + q(collect),
        "#           (or run that compare collect line anywhere the cache is seen, once the array is done)",
        "# Rerun:    failed tasks leave their results missing; generate this script again and resubmit.",
        "# Locally:  SLURM_ARRAY_TASK_ID=I bash THIS_SCRIPT   runs plan job I (what one array task does).",
        f"#SBATCH --job-name={name}",
        f"#SBATCH --array={array}",
        f"#SBATCH --cpus-per-task={threads}",
        "#SBATCH --ntasks=1",
        f"#SBATCH --output={log_dir}/%x-%A_%a.out",
    ]
    if partition:
        lines.append(f"#SBATCH --partition={sbatch_value('--partition', partition)}")
    if time_limit:
        lines.append(f"#SBATCH --time={sbatch_value('--time', time_limit)}")
    if mem:
        lines.append(f"#SBATCH --mem={sbatch_value('--mem', mem)}")
    for e in extra:
        lines.append(f"#SBATCH {e}")
    lines += [
        "set -euo pipefail",
        ': "${SLURM_ARRAY_TASK_ID:?submit with sbatch, or set SLURM_ARRAY_TASK_ID to a job index of the plan}"',
        f"cd {q(os.getcwd())}",
        f"exec {q(compare)} run-job {q(info.path)} --index \"$SLURM_ARRAY_TASK_ID\" --cache {q(cache)} "
        f"--threads \"${{SLURM_CPUS_PER_TASK:-{threads}}}\" --quiet" + (" --allow-commands" if allow_commands else ""),
        "",
    ]
    return "\n".join(lines)


def write(info: PlanInfo, cache: str, compare: str, out_script: str, out: str, **kw) -> str:
    """Writes the script (executable, atomically); returns the collect command."""
    out_script = os.path.abspath(out_script)
    log_dir = os.path.abspath(kw.pop("log_dir", None) or os.path.join(os.path.dirname(out_script), "slurm-logs"))
    text = script(info, os.path.abspath(cache), compare, os.path.abspath(out), log_dir, **kw)  # checks log_dir
    os.makedirs(log_dir, exist_ok=True)  # sbatch does not create it, and drops the log if it is missing
    tmp = out_script + f".tmp-{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.chmod(tmp, 0o755)
    os.replace(tmp, out_script)
    return collect_command(compare, info, os.path.abspath(cache), os.path.abspath(out))
