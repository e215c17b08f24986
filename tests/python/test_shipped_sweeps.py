"""Every file in scenes/ still loads: scenes through bs_scene, sweeps through
`compare plan` (which parses the sweep, every configuration's scene and every
method's options, and lists the jobs), so that a format change cannot leave a
shipped example broken until someone runs it for an hour."""
import json
import subprocess

import pytest

from conftest_tools import REPO, need

FILES = sorted((REPO / "scenes").glob("*.json"))


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_shipped_file_loads(path, tmp_path):
    is_sweep = "methods" in json.loads(path.read_text())
    if is_sweep:
        plan = tmp_path / "plan.json"
        cmd = [need("compare"), "plan", str(path), "--out", str(plan), "--cache", str(tmp_path / "cache")]
    else:
        cmd = [need("bs_scene"), str(path)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, f"{' '.join(cmd)}: {r.stderr.strip()}"
    if is_sweep:
        jobs = json.loads(plan.read_text())["jobs"]
        assert len(jobs) > 0, f"{path.name}: the plan has no jobs"
