"""The Slurm job-array script (issue 9, docs/distributed.md), without Slurm: generate it from the plan,
run each array task's command locally with SLURM_ARRAY_TASK_ID set, collect, and compare the table
with the local `compare run` (bit for bit except the measured-time columns)."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from conftest_tools import REPO

sys.path.insert(0, str(REPO))
import cluster_support as ct  # noqa: E402
from cluster.slurm import array_spec  # noqa: E402


def expand(spec: str) -> list[int]:
    """Slurm's --array syntax back to indices ("0-2,5%4" -> [0, 1, 2, 5])."""
    out = []
    for part in spec.split("%")[0].split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def sbatch_option(script: str, name: str) -> str:
    m = re.search(rf"^#SBATCH --{name}=(\S+)$", script, re.M)
    assert m, f"no #SBATCH --{name} in the script"
    return m.group(1)


def run_task(script, index: int, **env) -> subprocess.CompletedProcess:
    e = dict(os.environ, SLURM_ARRAY_TASK_ID=str(index), **env)
    return subprocess.run(["bash", str(script)], env=e, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    if not os.access(ct.compare_binary(), os.X_OK):
        pytest.fail(f"compare binary {ct.compare_binary()} is not built")
    d = tmp_path_factory.mktemp("local")
    ct.run_local(str(ct.SMALL_SWEEP), str(d / "out"), str(d / "cache"))
    return d / "out"


def test_array_spec_round_trips():
    for xs in ([0], [3, 4, 5], [0, 1, 2, 5, 7, 8, 9, 20], list(range(0, 40, 3)), [9, 2, 2, 3]):
        assert expand(array_spec(xs)) == sorted(set(xs))


def test_slurm_array_tasks_run_locally_give_the_local_table(local, tmp_path):
    cache, script = tmp_path / "cache", tmp_path / "job.sh"
    p = ct.cluster_cli("slurm", str(ct.SMALL_SWEEP), "--cache", str(cache), "--out", str(script),
                       "--threads-per-job", "1", "--max-parallel", "4", "--results", str(tmp_path / "out"))
    assert p.returncode == 0, p.stderr
    text = script.read_text()
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    assert os.access(script, os.X_OK)
    plan_path = next((cache / "plans").glob("*.json"))
    plan = json.loads(plan_path.read_text())
    indices = expand(sbatch_option(text, "array"))
    assert indices == list(range(len(plan["jobs"]))) and sbatch_option(text, "array").endswith("%4")
    assert sbatch_option(text, "cpus-per-task") == "1"
    # Outside an array task the script refuses to run.
    r = subprocess.run(["bash", str(script)], env={k: v for k, v in os.environ.items() if k != "SLURM_ARRAY_TASK_ID"},
                       capture_output=True, text=True)
    assert r.returncode != 0 and "SLURM_ARRAY_TASK_ID" in r.stderr
    # Three tasks now; the script generated again lists only the seven jobs still missing.
    for i in indices[:3]:
        r = run_task(script, i, SLURM_CPUS_PER_TASK="1")
        assert r.returncode == 0 and r.stdout.startswith("compare: ran "), r.stdout + r.stderr
    p = ct.cluster_cli("slurm", str(plan_path), "--cache", str(cache), "--out", str(script))
    assert p.returncode == 0, p.stderr
    again = expand(sbatch_option(script.read_text(), "array"))
    assert again == indices[3:]
    for i in again:
        r = run_task(script, i)
        assert r.returncode == 0 and r.stdout.startswith("compare: ran "), r.stdout + r.stderr
    # A task whose result is there (a resubmitted array) is a no-op.
    r = run_task(script, indices[0])
    assert r.returncode == 0 and r.stdout.startswith("compare: found "), r.stdout + r.stderr
    # Nothing left: no script, and the collect command is printed.
    p = ct.cluster_cli("slurm", str(plan_path), "--cache", str(cache), "--out", str(tmp_path / "none.sh"))
    assert p.returncode == 0 and "nothing to submit" in p.stdout and not (tmp_path / "none.sh").exists()
    # The collect line the script names.
    collect = re.search(r"^# Collect:  sbatch --dependency=afterany:JOBID --wrap (.+)$", text, re.M).group(1)
    r = subprocess.run(["bash", "-c", "eval " + collect], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    a, b = ct.load_table(str(tmp_path / "out")), ct.load_table(str(local))
    assert ct.without_timing(a) == ct.without_timing(b)
    assert ct.csv_without_timing(str(tmp_path / "out")) == ct.csv_without_timing(str(local))
