"""Outside methods in a sweep (compare/external_method.h): a program run per
job. Its rows must equal those of the same method built in, when the program
is beamshaft's own tool; failures and bad settings are reported clearly."""
import json
import os
import subprocess

import pytest

from conftest_tools import REPO, need

SET = ["camera.width=12", "camera.height=9", "psi.nz=8", "psi.nr=6", "psi.z_max=4", "psi.r_max=1"]


def tool(name):
    # Absolute: the program runs in the sweep's folder.
    return os.path.abspath(need(name))


def sweep(tmp_path, methods, kinds=("image", "psi")):
    s = {"name": "outside", "scene": str(REPO / "scenes" / "paper_like.json"), "set": SET, "kinds": list(kinds),
         "methods": methods,
         "reference": {k: v for k, v in {"image": {"budget": 4, "seed": 1}, "psi": {"budget": 2000, "seed": 1}}.items()
                       if k in kinds}}
    p = tmp_path / "sweep.json"
    p.write_text(json.dumps(s))
    return p


def run(tmp_path, sweep_file, *extra, allow=True):
    return subprocess.run([need("compare"), "run", str(sweep_file), "--cache", str(tmp_path / "cache"), "--out",
                           str(tmp_path / "out"), "--quiet", "--threads", "2", *(["--allow-commands"] if allow else []),
                           *extra],
                          capture_output=True, text=True, timeout=300)


def rows(tmp_path):
    return json.loads((tmp_path / "out" / "results.json").read_text())["rows"]


def test_outside_rows_equal_the_built_in_ones(tmp_path):
    nb, pt = tool("narrowbeam"), tool("pathtracer")
    methods = [
        {"name": "proposed", "kinds": ["image", "psi"]},
        {"name": "pathtracer", "budgets": [2]},
        {"name": "mine", "kinds": ["image"], "budget_unit": "steps",
         "command": [nb, "render", "{scene}", "--method", "proposed", "--out", "{out}", "--quiet", "--threads",
                     "{threads}"]},
        {"name": "mine_psi", "kinds": ["psi"],
         "command": [nb, "psi", "{scene}", "--model", "proposed", "--out", "{out}", "--quiet"]},
        {"name": "mine_mc", "kinds": ["image"], "deterministic": False, "budgets": [2], "budget_unit": "spp",
         "command": [pt, "{scene}", "--spp", "{budget}", "--seed", "{seed}", "--out", "{out}", "--quiet"]},
    ]
    p = run(tmp_path, sweep(tmp_path, methods))
    assert p.returncode == 0, p.stderr
    by = {(r["kind"], r["method"]): r for r in rows(tmp_path)}
    for mine, builtin in [(("image", "mine"), ("image", "proposed")), (("psi", "mine_psi"), ("psi", "proposed")),
                          (("image", "mine_mc"), ("image", "pathtracer"))]:
        a, b = by[mine], by[builtin]
        for k in ("rel_rms", "max_rel", "p95_rel", "noise_floor", "rel_rms_se", "elements"):
            assert a[k] == b[k], (mine, k, a[k], b[k])
        assert a["wall_time_s"] > 0
    assert by[("image", "mine_mc")]["method_noise"] == by[("image", "pathtracer")]["method_noise"]
    assert by[("image", "mine")]["budget_unit"] == "steps"
    # Planned again, every outside job is found in the cache.
    again = run(tmp_path, sweep(tmp_path, methods))
    assert again.returncode == 0, again.stderr
    plan = subprocess.run([need("compare"), "plan", str(tmp_path / "sweep.json"), "--cache", str(tmp_path / "cache"),
                           "--out", str(tmp_path / "plan.json")], capture_output=True, text=True, check=True)
    jobs = json.loads((tmp_path / "plan.json").read_text())["jobs"]
    assert all(j["cached"] for j in jobs), plan.stdout
    # Other executors run a plan's outside jobs from the plan alone (its sweep
    # keeps the command, with the working folder made absolute).
    i = next(k for k, j in enumerate(jobs) if j["method"] == "mine")
    job = [tool("compare"), "run-job", str(tmp_path / "plan.json"), "--index", str(i), "--cache",
           str(tmp_path / "cache2"), "--quiet"]
    refused = subprocess.run(job, capture_output=True, text=True, cwd="/")
    assert refused.returncode == 2 and "--allow-commands" in refused.stderr, refused.stderr
    assert not (tmp_path / "cache2").exists() or not any((tmp_path / "cache2").glob("*.exr"))
    one = subprocess.run(job + ["--allow-commands"], capture_output=True, text=True, cwd="/")
    assert one.returncode == 0, one.stderr
    assert (tmp_path / "cache2" / (jobs[i]["key"] + ".exr")).exists() or any((tmp_path / "cache2").rglob("*.exr"))


def test_outside_failures_name_the_program_and_its_last_words(tmp_path):
    script = tmp_path / "fail.sh"
    script.write_text("#!/bin/sh\necho 'my renderer: out of coffee' >&2\nexit 3\n")
    script.chmod(0o755)
    methods = [{"name": "broken", "kinds": ["image"], "command": [str(script), "{scene}", "{out}"]},
               {"name": "absent", "kinds": ["image"], "command": ["/no/such/program", "{out}"]},
               {"name": "silent", "kinds": ["image"], "command": ["true"]},
               {"name": "stuck", "kinds": ["image"], "command": ["sleep", "20"], "timeout_s": 0.3}]
    p = run(tmp_path, sweep(tmp_path, methods, kinds=("image",)))
    assert p.returncode == 1
    assert "exited with 3: my renderer: out of coffee" in p.stderr
    assert "cannot start '/no/such/program'" in p.stderr
    assert "silent" in p.stderr and "wrote no EXR" in p.stderr
    assert "'stuck' (sleep) ran over its timeout_s of 0.3 s" in p.stderr


def test_outside_wrong_raster_is_refused(tmp_path):
    nb = tool("narrowbeam")
    methods = [{"name": "wide", "kinds": ["image"],
                "command": [nb, "render", "{scene}", "--method", "proposed", "--out", "{out}", "--quiet",
                            "--set", "camera.width=13"]}]
    p = run(tmp_path, sweep(tmp_path, methods, kinds=("image",)))
    assert p.returncode == 1
    assert "13x9, the scene asks for 12x9" in p.stderr


@pytest.mark.parametrize("bad,expect", [
    ({"name": "proposed", "kinds": ["image"], "command": ["true"]}, "'proposed' already names a image method"),
    ({"name": "x", "command": ["true"]}, "methods.0.kinds"),
    ({"name": "x", "kinds": ["image"], "command": []}, "methods.0.command"),
    ({"name": "x", "kinds": ["image"], "command": ["true"], "colour": 1}, "methods.0.colour"),
    ({"name": "x", "kinds": ["image"], "command": ["true"], "working_dir": "nope"}, "methods.0.working_dir"),
    # another entry may not run an outside method without its command and budget rules
    ([{"name": "ext", "kinds": ["image"], "command": ["true"]}, {"name": "y", "method": "ext", "kinds": ["image"]}],
     "methods.1.method: 'ext' is an outside method"),
])
def test_outside_bad_settings_are_refused_before_work(tmp_path, bad, expect):
    p = run(tmp_path, sweep(tmp_path, bad if isinstance(bad, list) else [bad], kinds=("image",)))
    assert p.returncode == 2, p.stderr
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and expect in lines[0], lines
    assert not (tmp_path / "cache").exists()  # refused before any work: no folder made


def test_the_shipped_template_writes_what_compare_reads(tmp_path):
    """examples/outside_method.py as shipped: its EXR scores 0 against the
    built-in renderer it wraps, and carries its own timing."""
    nb = tool("narrowbeam")
    scene = tmp_path / "scene.json"
    s = json.loads((REPO / "scenes" / "paper_like.json").read_text())
    s["camera"].update(width=12, height=9)
    scene.write_text(json.dumps(s))
    env = dict(os.environ, BS_BUILD_DIR=os.path.dirname(os.path.dirname(nb)))
    py = str(REPO / ".venv" / "bin" / "python")
    subprocess.run([py, str(REPO / "examples" / "outside_method.py"), str(scene), str(tmp_path / "mine.exr"), "8"],
                   check=True, env=env, timeout=60)
    subprocess.run([nb, "render", str(scene), "--method", "proposed", "--set", "narrowbeam.steps=8", "--out",
                    str(tmp_path / "nb.exr"), "--quiet"], check=True)
    p = subprocess.run([tool("compare"), "score", str(tmp_path / "nb.exr"), str(tmp_path / "mine.exr"), "--channel",
                        "Y", "--json", str(tmp_path / "s.json")], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "s.json").read_text())["rel_rms"] == 0
    from reports.exr import read_exr
    assert float(read_exr(str(tmp_path / "mine.exr")).meta["wall_time_s"]) > 0


def test_a_sweep_with_commands_runs_nothing_without_allow_commands(tmp_path):
    marker = tmp_path / "RAN"
    methods = [{"name": "mine", "kinds": ["image"], "command": ["touch", str(marker)]}]
    p = run(tmp_path, sweep(tmp_path, methods, kinds=("image",)), allow=False)
    assert p.returncode == 2, p.stderr
    assert "runs programs" in p.stderr and "touch" in p.stderr and "--allow-commands" in p.stderr
    assert not marker.exists()
    # Refused before any work: nothing written, not even the cache or output folder.
    assert not (tmp_path / "cache").exists() and not (tmp_path / "out").exists()


def _script(tmp_path, name, body):
    f = tmp_path / name
    f.write_text("#!/bin/sh\n" + body)
    f.chmod(0o755)
    return str(f)


def test_outside_temporary_folder_is_private_and_fresh(tmp_path):
    """The program's folder is made by mkdtemp (mode 0700, a name nobody can
    guess from the pid) and removed afterwards."""
    seen = tmp_path / "seen.txt"
    s = _script(tmp_path, "probe.sh", f'd=$(dirname "$1"); stat -c "%a %U" "$d" > {seen}; echo "$d" >> {seen}; '
                                      f'ls -A "$d" >> {seen}; exit 1\n')
    p = run(tmp_path, sweep(tmp_path, [{"name": "probe", "kinds": ["image"], "command": [s, "{out}"]}],
                            kinds=("image",)))
    assert p.returncode == 1
    mode_owner, folder, *files = seen.read_text().split("\n")
    assert mode_owner.split()[0] == "700", mode_owner
    assert str(os.getpid()) not in os.path.basename(folder)
    assert sorted(f for f in files if f) == ["log.txt", "scene.json"]
    assert not os.path.exists(folder), "the temporary folder was left behind"


def test_outside_output_must_be_a_fresh_regular_file(tmp_path):
    """A link to another file, or a file older than the run, is not a result
    (a planted or forged output)."""
    nb = tool("narrowbeam")
    scene = tmp_path / "s.json"
    sc = json.loads((REPO / "scenes" / "paper_like.json").read_text())
    sc["camera"].update(width=12, height=9)
    scene.write_text(json.dumps(sc))
    old = tmp_path / "old.exr"
    subprocess.run([nb, "render", str(scene), "--method", "proposed", "--out", str(old), "--quiet"], check=True)
    os.utime(old, (1e9, 1e9))  # 2001
    link = _script(tmp_path, "link.sh", f'ln -s {old} "$1"\n')
    stale = _script(tmp_path, "stale.sh", f'cp -p {old} "$1"\n')
    methods = [{"name": "link", "kinds": ["image"], "channel": "medium", "command": [link, "{out}"]},
               {"name": "stale", "kinds": ["image"], "channel": "medium", "command": [stale, "{out}"]}]
    p = run(tmp_path, sweep(tmp_path, methods, kinds=("image",)))
    assert p.returncode == 1, p.stderr
    assert "'link'" in p.stderr and "not a regular file" in p.stderr
    assert "'stale'" in p.stderr and "predates the program's start" in p.stderr


def test_outside_timeout_ends_the_whole_process_group(tmp_path):
    pidfile = tmp_path / "child.pid"
    s = _script(tmp_path, "spawner.sh", f"sleep 60 &\necho $! > {pidfile}\nwait\n")
    p = run(tmp_path, sweep(tmp_path, [{"name": "spawner", "kinds": ["image"], "command": [s], "timeout_s": 1}],
                            kinds=("image",)))
    assert p.returncode == 1 and "timeout_s" in p.stderr, p.stderr
    child = int(pidfile.read_text())
    try:
        os.kill(child, 0)
        alive = open(f"/proc/{child}/stat").read().split()[2] != "Z"
    except (ProcessLookupError, FileNotFoundError):
        alive = False
    assert not alive, "the program's child outlived its timeout"


def test_outside_timing_is_said_in_the_row(tmp_path):
    """The template reports its renderer's own time; a program that writes
    none is timed whole less its interpreter's measured start-up."""
    nb = tool("narrowbeam")
    py = str(REPO / ".venv" / "bin" / "python")
    wrapper = tmp_path / "plain.py"
    wrapper.write_text("import subprocess, sys\n"
                       f"sys.path.insert(0, {str(REPO)!r})\n"
                       "from reports.exr import read_exr, write_exr\n"
                       f"subprocess.run([{nb!r}, 'render', sys.argv[1], '--method', 'proposed', '--out', sys.argv[2] + '.nb.exr',"
                       " '--quiet'], check=True)\n"
                       "write_exr(sys.argv[2], {'medium': read_exr(sys.argv[2] + '.nb.exr').channel('medium')})\n")
    env_build = os.path.dirname(os.path.dirname(nb))
    methods = [{"name": "plain", "kinds": ["image"], "channel": "medium", "command": [py, str(wrapper), "{scene}", "{out}"]},
               {"name": "template", "kinds": ["image"], "channel": "Y", "budgets": [8],
                "command": ["env", f"BS_BUILD_DIR={env_build}", py, str(REPO / "examples" / "outside_method.py"),
                            "{scene}", "{out}", "{budget}"]}]
    p = run(tmp_path, sweep(tmp_path, methods, kinds=("image",)))
    assert p.returncode == 0, p.stderr
    by = {r["method"]: r for r in rows(tmp_path)}
    assert by["template"]["timing"].startswith("the program's own"), by["template"]["timing"]
    assert "start-up of python" in by["plain"]["timing"], by["plain"]["timing"]
    assert by["template"]["timing_repeats"] >= 1
