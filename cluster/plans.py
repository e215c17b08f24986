"""Plans on the submitting side: the compare binary, planning a sweep, which jobs are missing.

A plan is `compare plan`'s JSON (format "beamshaft-compare-plan/1"): "jobs" in
a fixed order, each with its cache "key"; job i's result is <cache>/<key>.exr.
A sweep given instead of a plan is planned here with absolute paths, so that
the plan's base_dir means the same on every worker, and the plan is stored
under <cache>/plans/ (storage every worker sees) named by its content.

Which jobs are missing is compare's own judgement, never a file test here:
`compare plan --cache` for a sweep and `compare status PLAN --cache` for a
plan load every cached result, check its key, raster and channels, and set a
bad file aside as <key>.exr.bad. Job labels in the logs are compare's words
too (the plan's "label").

Every plan, given or made here, is checked (check_plan) before any of it is
used: a key becomes a file name in the cache and a Dask task key, a name a file
name and a line of the Slurm script, a config id a log line. A plan file is
input from anyone, and compare's own checks may change, so this does not rely
on them.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shlex
import pathlib
import re
import shutil
import subprocess

PLAN_FORMAT = "beamshaft-compare-plan/1"
KEY = re.compile(r"[0-9a-f]{32}")              # compare/hash.h hash_hex: 32 lowercase hex digits
CONFIG_ID = re.compile(r"c[0-9]+-[0-9a-f]{8}")  # compare/sweep.cpp: c<index>-<8 hex of the scene's hash>
REPO = pathlib.Path(__file__).resolve().parents[1]


class ClusterError(Exception):
    """Bad input or a failed step, reported as one line (exit 2)."""


def find_compare(explicit: str | None = None) -> str:
    """The compare binary: --compare, env BS_COMPARE, $BS_BUILD_DIR/compare/compare, build/, PATH."""
    cands = [explicit, os.environ.get("BS_COMPARE")]
    if os.environ.get("BS_BUILD_DIR"):
        cands.append(os.path.join(os.environ["BS_BUILD_DIR"], "compare", "compare"))
    cands += [str(REPO / "build" / "compare" / "compare"), shutil.which("compare")]
    for c in cands:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    if explicit:
        raise ClusterError(f"--compare {explicit}: not an executable file")
    raise ClusterError("compare binary not found: build it (ninja -C build compare) or give --compare PATH")


def read_json(path: str) -> dict:
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise ClusterError(f"{path}: cannot read: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise ClusterError(f"{path}: not valid JSON: {e}") from None


def printable(what: str, v) -> str:
    """v if it is a string without control characters (str.isprintable: no newline, CR, tab, escape, NUL,
    Unicode line separators), which could end a line of a script or a log and start a new one."""
    if not isinstance(v, str) or not v.isprintable():
        raise ClusterError(f"{what} {v!r}: must be a string without control characters")
    return v


def check_plan(plan: dict, path: str) -> dict:
    """Refuses a plan unless the fields this package writes into file names, Slurm scripts, Dask task keys
    and logs are in compare's own formats. Returns plan."""
    def fail(what: str, v) -> None:
        raise ClusterError(f"{path}: {what} {v!r}: not as compare writes it")

    def items(field: str) -> list[dict]:
        v = plan.get(field, None if field == "jobs" else [])
        if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
            fail(field, type(v).__name__)
        return v

    def check(what: str, v, form: re.Pattern, empty_ok: bool = False) -> None:
        if not (isinstance(v, str) and (form.fullmatch(v) or (empty_ok and v == ""))):
            fail(what, v)

    if not isinstance(plan, dict):
        fail("plan", type(plan).__name__)
    sweep = plan.get("sweep")
    name = sweep.get("name") if isinstance(sweep, dict) else None
    # It names <cache>/plans/<name>-<hash>.json and out/<name>: one path component.
    if not isinstance(name, str) or not name.isprintable() or "/" in name or name in ("", ".", ".."):
        fail("sweep name", name)
    for c in items("configs"):
        check("config id", c.get("id"), CONFIG_ID)
    for j in items("jobs"):
        check("job key", j.get("key"), KEY)
        ids = j.get("configs", [])
        if not isinstance(ids, list):
            fail(f"job {j['key']}: configs", ids)
        for c in ids:
            check(f"job {j['key']}: config id", c, CONFIG_ID)
        for f in ("role", "kind", "method", "budget_unit", "label"):  # printed in logs
            if f in j and not (isinstance(j[f], str) and j[f].isprintable()):
                fail(f"job {j['key']}: {f}", j[f])
    for r in items("rows"):
        check("row config_id", r.get("config_id"), CONFIG_ID)
        check("row job_key", r.get("job_key"), KEY)
        check("row ref_key", r.get("ref_key", ""), KEY, empty_ok=True)
        chunks = r.get("ref_keys", [])
        if not isinstance(chunks, list):
            fail("row ref_keys", chunks)
        for k in chunks:
            check("row ref_keys entry", k, KEY)
    for r in items("references"):
        check("reference config_id", r.get("config_id"), CONFIG_ID)
        keys = r.get("keys", [])
        if not isinstance(keys, list) or not keys:
            fail("reference keys", keys)
        for k in keys:
            check("reference key", k, KEY)
    return plan


def content_hash(plan: dict) -> str:
    """Hash of a plan without its cache status (which changes as jobs finish)."""
    p = dict(plan)
    p.pop("cache_dir", None)
    p["jobs"] = [{k: v for k, v in j.items() if k != "cached"} for j in plan["jobs"]]
    return hashlib.sha256(json.dumps(p, sort_keys=True).encode()).hexdigest()[:16]


@dataclasses.dataclass
class PlanInfo:
    path: str            # absolute path of the plan file (what workers read)
    plan: dict
    missing: list[int]   # plan indices of the jobs whose results are not in the cache
    validated: bool      # a sweep planned now (so it can be planned again when pilots finish)

    @property
    def jobs(self) -> list[dict]:
        return self.plan["jobs"]

    @property
    def name(self) -> str:
        return self.plan["sweep"]["name"]


def run_compare(compare: str, args: list[str], what: str) -> subprocess.CompletedProcess:
    p = subprocess.run([compare, *args], capture_output=True, text=True)
    if p.returncode != 0:
        msg = (p.stderr.strip() or p.stdout.strip() or f"exit {p.returncode}").splitlines()[-1]
        raise ClusterError(f"{what} failed: {msg}")
    return p


def prepare(path: str, cache: str, compare: str, plan_out: str | None = None) -> PlanInfo:
    """Loads a plan, or plans a sweep into <cache>/plans/ (or plan_out); finds the missing jobs."""
    path = os.path.abspath(path)
    cache = os.path.abspath(cache)
    j = read_json(path)
    os.makedirs(cache, exist_ok=True)
    if isinstance(j, dict) and "jobs" in j:
        if j.get("format") != PLAN_FORMAT:
            raise ClusterError(f"{path}: not a compare plan (format {j.get('format')!r}, expected {PLAN_FORMAT!r})")
        check_plan(j, path)
        info = PlanInfo(path, j, [], validated=False)
        info.missing = [i for i, have in enumerate(present(info, cache, compare)) if not have]
        return info
    plans_dir = os.path.dirname(os.path.abspath(plan_out)) if plan_out else os.path.join(cache, "plans")
    os.makedirs(plans_dir, exist_ok=True)
    tmp = os.path.join(plans_dir, f".planning-{os.getpid()}.json")
    try:
        run_compare(compare, ["plan", path, "--out", tmp, "--cache", cache], f"compare plan {path}")
        plan = check_plan(read_json(tmp), f"compare plan {path}")
        final = os.path.abspath(plan_out) if plan_out else os.path.join(
            plans_dir, f"{plan['sweep']['name']}-{content_hash(plan)}.json")
        os.replace(tmp, final)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    missing = [i for i, job in enumerate(plan["jobs"]) if not job.get("cached", False)]
    return PlanInfo(final, plan, missing, validated=True)


def present(info: PlanInfo, cache: str, compare: str) -> list[bool]:
    """Which jobs have a valid result in the cache, as compare itself judges it (`compare status`:
    the result loads and matches its job, not merely a file of that name)."""
    p = run_compare(compare, ["status", info.path, "--cache", cache], f"compare status {info.path}")
    try:
        cached = json.loads(p.stdout)["cached"]
    except (ValueError, KeyError, TypeError) as e:
        raise ClusterError(f"compare status {info.path}: unreadable answer ({e})") from None
    if not isinstance(cached, list) or len(cached) != len(info.jobs) or not all(isinstance(c, bool) for c in cached):
        raise ClusterError(f"compare status {info.path}: {len(info.jobs)} jobs, answer {cached!r:.80}")
    return cached


def job_label(job: dict) -> str:
    """compare's own words for a job (`compare plan` writes them), for logs."""
    return job.get("label") or job["key"]


def outside_commands(info) -> list[str]:
    """The programs the plan's outside methods run, one line each ("name: argv"): a sweep file with
    commands is code, so nothing runs them without the user's --allow-commands."""
    out = []
    for m in info.plan.get("sweep", {}).get("methods", []):
        if isinstance(m, dict) and "command" in m:
            out.append(f"{m.get('name', '?')}: " + " ".join(shlex.quote(str(a)) for a in m["command"]))
    return out
