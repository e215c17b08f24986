"""Hostile plans and options for python -m cluster (issue 16, item 2; docs/distributed.md).

A plan file is input from anyone, and the plan compare writes is checked
again: cluster/ must not rely on compare refusing a field. A sweep name with
a newline used to land raw in a comment line of the Slurm script and run as
a command; a job key is a file name in the cache. Everything here runs
without the compare binary: the plans are written by the test, and
`--compare` is a stub that records how it was called.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from conftest_tools import REPO

sys.path.insert(0, str(REPO))
import cluster_support as ct  # noqa: E402
from cluster.plans import PlanInfo, ClusterError  # noqa: E402
from cluster import slurm  # noqa: E402

PWNED_NAME = "nice\nid > PWNED\n#"
KEYS = ["0123456789abcdef0123456789abcdef", "fedcba9876543210fedcba9876543210"]
CONFIG = "c0-0123abcd"

# The stub compare: `plan SWEEP --out FILE ...` writes the plan in $STUB_PLAN to FILE (a compare that
# let a field through); `status PLAN` answers that nothing is cached; anything else appends its arguments, NUL-separated, to $STUB_CALLS.
STUB = """#!/bin/bash
if [ "$1" = plan ]; then cp "$STUB_PLAN" "$4"; exit 0; fi
if [ "$1" = status ]; then  # nothing cached
  exec python3 -c 'import json, sys; print(json.dumps({"cached": [False] * len(json.load(open(sys.argv[1]))["jobs"])}))' "$2"
fi
printf '%s\\0' "$@" >> "$STUB_CALLS"
echo "compare: ran stub"
"""


def make_plan(name="hostile", keys=KEYS, config=CONFIG) -> dict:
    """A plan in compare's format (compare/plan.cpp plan_to_json): a reference and one method run."""
    job = {"role": "reference", "kind": "psi", "method": "photon_count", "method_version": "1",
           "budget_unit": "photons", "budget": 100, "samples": 100, "seed": 1, "deterministic": False,
           "scene": {}, "base_dir": "/", "configs": [config]}
    return {"format": "beamshaft-compare-plan/1", "pending_references": 0,
            "sweep": {"name": name, "metrics": {"psi_axis_bins": 4, "floor_fraction": 0.001,
                                                 "above_noise_factor": 3.0}},
            "configs": [{"id": config, "index": 0, "params": {}, "scene": {}, "base_dir": "/"}],
            "jobs": [dict(job, key=keys[0]), dict(job, key=keys[1], role="method", method="proposed",
                                                  budget_unit="samples", deterministic=True)],
            "rows": [{"config_id": config, "params": {}, "kind": "psi", "method": "proposed",
                      "budget_unit": "samples", "budget": 100, "seed": 0, "job_key": keys[1], "ref_key": keys[0],
                      "reference": "photon_count photons=100 seed=1"}]}


@pytest.fixture
def stub(tmp_path, monkeypatch):
    s = tmp_path / "stub-compare"
    s.write_text(STUB)
    s.chmod(0o755)
    monkeypatch.setenv("STUB_CALLS", str(tmp_path / "calls"))  # cluster_cli passes the environment on
    monkeypatch.setenv("STUB_PLAN", str(tmp_path / "stub-plan.json"))
    return s


def cli(stub, *args):
    return ct.cluster_cli(*args, "--compare", str(stub), timeout=60)


def write_plan(tmp_path, plan, name="plan.json"):
    p = tmp_path / name
    p.write_text(json.dumps(plan))
    return p


def run_script(script, cwd, index=0):
    """One array task, as `SLURM_ARRAY_TASK_ID=I bash job.sh` in cwd."""
    return subprocess.run(["bash", str(script)], cwd=str(cwd), capture_output=True, text=True, timeout=30,
                          env=dict(os.environ, SLURM_ARRAY_TASK_ID=str(index), STUB_CALLS=str(cwd / "calls")))


def assert_refused_and_harmless(p, script, tmp_path, what):
    """Refused with exit 2 naming `what`, and, had a script been written anyway, running it runs nothing
    injected (checked first, so that the old code's failure is the PWNED file)."""
    if script.exists():
        run_script(script, tmp_path)
        assert not (tmp_path / "PWNED").exists(), "the script ran an injected command:\n" + script.read_text()
    assert p.returncode == 2 and what in p.stderr, (p.returncode, p.stdout, p.stderr)
    assert not script.exists()
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr  # one line: the value is shown escaped


def test_a_valid_plan_is_taken_and_its_script_runs_exactly_the_job(stub, tmp_path):
    """The control: the plan the refusals below alter is taken, and values that are printable but hostile
    to a shell (a cache folder named with $( ), quotes and ;) reach compare as they are, as shell words."""
    cache = tmp_path / "c $(touch PWNED) ';x\"`id`"
    plan = write_plan(tmp_path, make_plan())
    script = tmp_path / "job.sh"
    p = cli(stub, "slurm", str(plan), "--cache", str(cache), "--out", str(script), "--partition", "gpu,cpu",
            "--time", "1-00:00:00", "--mem", "8G", "--sbatch=--account=lab")
    assert p.returncode == 0, p.stderr
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    r = run_script(script, tmp_path, index=1)
    assert r.returncode == 0, r.stderr
    assert not (tmp_path / "PWNED").exists() and not (REPO / "PWNED").exists()
    calls = (tmp_path / "calls").read_text().split("\0")[:-1]
    assert calls == ["run-job", str(plan), "--index", "1", "--cache", str(cache), "--threads", "1", "--quiet"]


@pytest.mark.parametrize("field, plan, what", [
    ("name", make_plan(name=PWNED_NAME), "sweep name 'nice\\nid > PWNED\\n#'"),
    ("name", make_plan(name="../../escaped"), "sweep name"),
    ("key", make_plan(keys=["../../X", KEYS[1]]), "job key '../../X'"),
    ("key", make_plan(keys=[KEYS[0].upper(), KEYS[1]]), "job key"),
    ("key", make_plan(keys=[KEYS[0][:-1], KEYS[1]]), "job key"),
    ("config", make_plan(config="c0-0123abcd\nid > PWNED"), "config id 'c0-0123abcd\\nid > PWNED'"),
], ids=["name-newline", "name-dotdot", "key-dotdot", "key-uppercase", "key-short", "config-newline"])
def test_a_plan_file_with_a_hostile_field_is_refused(stub, tmp_path, field, plan, what):
    plan_file = write_plan(tmp_path, plan)
    script = tmp_path / "job.sh"
    p = cli(stub, "slurm", str(plan_file), "--cache", str(tmp_path / "cache"), "--out", str(script))
    assert_refused_and_harmless(p, script, tmp_path, what)
    # The Dask path refuses it before it connects (nothing listens on port 9: the old code said so instead).
    p = cli(stub, "dask", str(plan_file), "--cache", str(tmp_path / "cache"), "--scheduler",
            "tcp://127.0.0.1:9", "--wait-workers", "2")
    assert p.returncode == 2 and what in p.stderr, p.stderr
    assert not (tmp_path / "calls").exists()


@pytest.mark.parametrize("name", [PWNED_NAME, "../../escaped"], ids=["newline", "dotdot"])
def test_a_hostile_name_in_the_plan_compare_writes_is_refused(stub, tmp_path, name):
    """A sweep given: the stub stands for a compare that let the name through to its plan."""
    write_plan(tmp_path, make_plan(name=name), "stub-plan.json")
    sweep = tmp_path / "sweep.json"
    sweep.write_text("{}")
    script = tmp_path / "job.sh"
    p = cli(stub, "slurm", str(sweep), "--cache", str(tmp_path / "cache"), "--out", str(script))
    assert_refused_and_harmless(p, script, tmp_path, "sweep name")
    written = [str(f.relative_to(tmp_path)) for f in tmp_path.rglob("*") if f.is_file()]
    assert sorted(written) == ["stub-compare", "stub-plan.json", "sweep.json"], written  # no plan kept anywhere


@pytest.mark.parametrize("option", ["--partition=gpu\nid > PWNED", "--time=1:00 \nid > PWNED",
                                    "--mem=8G\rid > PWNED", "--sbatch=--account=lab\nid > PWNED",
                                    "--sbatch=id > PWNED", "--log-dir={tmp}/logs\nid > PWNED",
                                    "--log-dir={tmp}/logs and spaces", "--partition=a b"])
def test_hostile_sbatch_values_are_refused(stub, tmp_path, option):
    plan = write_plan(tmp_path, make_plan())
    script = tmp_path / "job.sh"
    p = cli(stub, "slurm", str(plan), "--cache", str(tmp_path / "cache"), "--out", str(script),
            option.format(tmp=tmp_path))
    assert_refused_and_harmless(p, script, tmp_path, option.split("=")[0])
    assert not any("PWNED" in f.name or "spaces" in f.name for f in tmp_path.rglob("*"))  # no log folder either


def test_script_refuses_what_bypasses_the_plan_check(tmp_path):
    """slurm.script() itself, given a PlanInfo no plan check has seen: a name or a path with a newline."""
    good = PlanInfo(str(tmp_path / "plan.json"), make_plan(), [0, 1], validated=False)
    text = slurm.script(good, str(tmp_path), "/bin/compare", str(tmp_path / "out"), str(tmp_path / "logs"))
    assert "#SBATCH --array=0-1" in text
    bad = PlanInfo(str(tmp_path / "plan.json"), make_plan(name=PWNED_NAME), [0, 1], validated=False)
    with pytest.raises(ClusterError, match="sweep name"):
        slurm.script(bad, str(tmp_path), "/bin/compare", str(tmp_path / "out"), str(tmp_path / "logs"))
    for kw in ({"cache": str(tmp_path / "a\nid > PWNED")}, {"compare": "/bin/compare\nid"},
               {"out": str(tmp_path / "o\u2028ut")}):
        args = dict(cache=str(tmp_path), compare="/bin/compare", out=str(tmp_path / "out"),
                    log_dir=str(tmp_path / "logs"))
        args.update(kw)
        with pytest.raises(ClusterError, match="control characters"):
            slurm.script(good, **args)


def test_a_plan_with_commands_runs_nothing_without_allow_commands(stub, tmp_path):
    """A sweep's outside methods are code: cluster refuses to send them to a cluster unless the user says
    --allow-commands, and then passes that on to every run-job (compare refuses them otherwise)."""
    plan = make_plan()
    plan["sweep"]["methods"] = [{"name": "mine", "kinds": ["psi"], "command": ["touch", "/tmp/owned"]}]
    plan_file = write_plan(tmp_path, plan)
    script = tmp_path / "job.sh"
    p = cli(stub, "slurm", str(plan_file), "--cache", str(tmp_path / "cache"), "--out", str(script))
    assert p.returncode == 2 and "--allow-commands" in p.stderr and "touch" in p.stderr, p.stderr
    assert not script.exists()
    p = cli(stub, "slurm", str(plan_file), "--cache", str(tmp_path / "cache"), "--out", str(script),
            "--allow-commands")
    assert p.returncode == 0, p.stderr
    assert "run-job" in script.read_text() and "--allow-commands" in script.read_text()
