"""Hostile input for every command-line tool (issue 8): each bad input must
give a non-zero exit, one clear line on stderr naming the problem, within a
second, and leave an existing output file untouched."""
import json
import math
import os
import pathlib
import resource
import stat
import subprocess
import sys

import pytest

from conftest_tools import REPO, TOOLS, need  # noqa: E402

BASE = json.loads((REPO / "scenes" / "paper_like.json").read_text())

# tool label -> argv prefix (after the binary) and the flag that names the output
INVOCATIONS = {
    "bs_scene": (["bs_scene"], [], None),
    "pathtracer": (["pathtracer"], ["--spp", "1"], "--out"),
    "photon_count": (["photon_count"], ["--photons", "1000"], "--out"),
    "narrowbeam psi": (["narrowbeam", "psi"], ["--model", "proposed"], "--out"),
    "narrowbeam render": (["narrowbeam", "render"], ["--method", "proposed"], "--out"),
}


def scene_with(tmp_path, mutate=None, text=None, name="scene.json"):
    p = tmp_path / name
    if text is not None:
        p.write_text(text)
        return p
    s = json.loads(json.dumps(BASE))
    if mutate:
        mutate(s)
    p.write_text(json.dumps(s))
    return p


def set_path(obj, path, value):
    keys = path.split(".")
    for k in keys[:-1]:
        obj = obj[int(k)] if isinstance(obj, list) else obj.setdefault(k, {})
    obj[keys[-1]] = value


CASES = {
    "missing file": lambda t: t / "does-not-exist.json",
    "truncated json": lambda t: scene_with(t, text=json.dumps(BASE)[:-17]),
    "not json": lambda t: scene_with(t, text="\x00\x01 this is not json"),
    "wrong type": lambda t: scene_with(t, lambda s: set_path(s, "medium.sigma_t", "one")),
    "unknown key": lambda t: scene_with(t, lambda s: set_path(s, "medium.sigma_x", 1.0)),
    "negative sigma_t": lambda t: scene_with(t, lambda s: set_path(s, "medium.sigma_t", -1.0)),
    "albedo above 1": lambda t: scene_with(t, lambda s: set_path(s, "medium.albedo", 1.5)),
    "zero beam direction": lambda t: scene_with(t, lambda s: set_path(s, "beams.0.direction", [0, 0, 0])),
    "fov 180": lambda t: scene_with(t, lambda s: set_path(s, "camera.fov_deg", 180)),
    "huge image": lambda t: scene_with(t, lambda s: (set_path(s, "camera.width", 10**6),
                                                     set_path(s, "camera.height", 10**6))),
    "huge grid": lambda t: scene_with(t, lambda s: (set_path(s, "psi.nz", 10**6), set_path(s, "psi.nr", 10**6))),
    "missing obj": lambda t: scene_with(t, lambda s: set_path(s, "geometry", [{"type": "obj", "file": "nope.obj"}])),
    "corrupt obj": lambda t: (
        (t / "bad.obj").write_text("v 0 0 0\nf 1 2 3\n"),
        scene_with(t, lambda s: set_path(s, "geometry", [{"type": "obj", "file": "bad.obj"}])))[1],
    # Issue 16: a face over 1024 vertices (triangulation is quadratic in it).
    "obj face of 1025 vertices": lambda t: (
        (t / "poly.obj").write_text(
            "".join(f"v {math.cos(i / 163.0)} {math.sin(i / 163.0)} 0\n" for i in range(1025))
            + "f " + " ".join(str(i + 1) for i in range(1025)) + "\n"),
        scene_with(t, lambda s: set_path(s, "geometry", [{"type": "obj", "file": "poly.obj"}])))[1],
    # Issue 16: inputs that are not regular files (a FIFO would block, /dev/zero never end).
    "scene is a fifo": lambda t: (os.mkfifo(t / "pipe.json"), t / "pipe.json")[1],
    "scene is /dev/zero": lambda t: pathlib.Path("/dev/zero"),
}


def available(label):
    exe = TOOLS[INVOCATIONS[label][0][0]]
    return exe.exists()


def run(argv, timeout=10):
    """Runs a tool; returns the process and the CPU seconds it used.

    "Within a second" is checked on the child's own CPU time (user + system):
    wall time on a loaded 2-core CI machine mostly measures the scheduler and
    the dynamic loader, not whether the tool did work before refusing."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return p, cpu


def check_refusal(p, elapsed, what):
    assert p.returncode != 0, f"{what}: exit 0; stdout={p.stdout!r}"
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    assert len(lines) == 1, f"{what}: expected one line on stderr, got {lines!r}"
    assert "error" in lines[0].lower(), f"{what}: {lines[0]!r}"
    assert elapsed < 1.0, f"{what}: used {elapsed:.2f} s of CPU"


@pytest.mark.parametrize("label", list(INVOCATIONS))
@pytest.mark.parametrize("case", list(CASES))
def test_bad_scene_refused(tmp_path, label, case):
    if not available(label):
        pytest.skip(f"{label} not built")
    prefix, extra, out_flag = INVOCATIONS[label]
    scene = CASES[case](tmp_path)
    argv = [str(TOOLS[prefix[0]])] + prefix[1:] + [str(scene)] + extra
    out = tmp_path / "existing.exr"
    out.write_bytes(b"precious")
    if out_flag:
        argv += [out_flag, str(out)]
    p, elapsed = run(argv)
    check_refusal(p, elapsed, f"{label} / {case}")
    assert out.read_bytes() == b"precious", f"{label} / {case}: touched the existing output"
    leftovers = [f.name for f in tmp_path.iterdir() if ".tmp-" in f.name]
    assert not leftovers, f"temporary files left behind: {leftovers}"


@pytest.mark.parametrize("label", [l for l, v in INVOCATIONS.items() if v[2]])
def test_unwritable_output_refused(tmp_path, label):
    if not available(label):
        pytest.skip(f"{label} not built")
    prefix, extra, out_flag = INVOCATIONS[label]
    argv = [str(TOOLS[prefix[0]])] + prefix[1:] + [str(REPO / "scenes" / "paper_like.json")] + extra
    p, elapsed = run(argv + [out_flag, str(tmp_path / "no" / "such" / "dir" / "out.exr")])
    check_refusal(p, elapsed, f"{label} / missing output folder")
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o555)
    if os.access(ro, os.W_OK):  # root ignores permission bits: use /proc instead
        target = "/proc/beamshaft-cannot-write/out.exr"
    else:
        target = str(ro / "out.exr")
    p, elapsed = run(argv + [out_flag, target])
    check_refusal(p, elapsed, f"{label} / unwritable output")


@pytest.mark.parametrize("label,argv_extra", [
    ("photon_count", ["--photons", str(10**12)]),
    ("pathtracer", ["--spp", str(10**12)]),
])
def test_huge_budget_refused(tmp_path, label, argv_extra):
    if not available(label):
        pytest.skip(f"{label} not built")
    prefix, _, out_flag = INVOCATIONS[label]
    argv = [str(TOOLS[prefix[0]])] + prefix[1:] + [str(REPO / "scenes" / "paper_like.json")] + argv_extra
    p, elapsed = run(argv + [out_flag, str(tmp_path / "out.exr")])
    check_refusal(p, elapsed, f"{label} / huge budget")
    assert not (tmp_path / "out.exr").exists()


@pytest.mark.parametrize("label", ["pathtracer", "photon_count"])
def test_corrupt_resume_refused(tmp_path, label):
    if not available(label):
        pytest.skip(f"{label} not built")
    prefix, extra, out_flag = INVOCATIONS[label]
    bad = tmp_path / "partial.exr"
    bad.write_bytes(b"v/1\x01" + b"\x00" * 100)
    out = tmp_path / "out.exr"
    out.write_bytes(b"precious")
    argv = [str(TOOLS[prefix[0]])] + prefix[1:] + [str(REPO / "scenes" / "paper_like.json")] + extra
    p, elapsed = run(argv + ["--resume", str(bad), out_flag, str(out)])
    check_refusal(p, elapsed, f"{label} / corrupt resume")
    assert out.read_bytes() == b"precious"


# --- issue 16 items 7 and 14 ---------------------------------------------------

def special_file(tmp_path, kind, name="special.exr"):
    """A non-regular file under tmp_path (never the machine's own /dev/null)."""
    p = tmp_path / name
    if kind == "fifo":
        os.mkfifo(p)
    elif kind == "directory":
        p.mkdir()
    elif kind == "symlink":
        (tmp_path / "target.exr").write_bytes(b"precious")
        p.symlink_to(tmp_path / "target.exr")
    elif kind == "device":
        try:
            os.mknod(p, stat.S_IFCHR | 0o600, os.makedev(1, 3))  # a null device of our own
        except PermissionError:
            pytest.skip("mknod needs root")
    return p


def file_type(p):
    return stat.S_IFMT(os.lstat(p).st_mode)


@pytest.mark.parametrize("kind", ["fifo", "directory", "symlink", "device"])
@pytest.mark.parametrize("label", [l for l, v in INVOCATIONS.items() if v[2]])
def test_non_regular_output_refused(tmp_path, label, kind):
    """--out naming a FIFO, folder, link or device node: one line, exit 2, the node untouched."""
    if not available(label):
        pytest.skip(f"{label} not built")
    prefix, extra, out_flag = INVOCATIONS[label]
    target = special_file(tmp_path, kind)
    before = file_type(target)
    argv = [str(TOOLS[prefix[0]])] + prefix[1:] + [str(REPO / "scenes" / "paper_like.json")] + extra
    p, elapsed = run(argv + [out_flag, str(target)])
    check_refusal(p, elapsed, f"{label} / --out {kind}")
    assert p.returncode == 2, p.stderr
    assert file_type(target) == before, f"{label}: --out {kind} was replaced"
    if kind == "symlink":
        assert (tmp_path / "target.exr").read_bytes() == b"precious"


@pytest.mark.parametrize("label", ["narrowbeam psi", "photon_count"])
def test_non_regular_sibling_output_refused(tmp_path, label):
    """FILE.json beside --out FILE.exr is a FIFO: refused before the run, not replaced after it."""
    if not available(label):
        pytest.skip(f"{label} not built")
    prefix, extra, out_flag = INVOCATIONS[label]
    os.mkfifo(tmp_path / "out.json")
    argv = [str(TOOLS[prefix[0]])] + prefix[1:] + [str(REPO / "scenes" / "paper_like.json")] + extra
    p, elapsed = run(argv + [out_flag, str(tmp_path / "out.exr")])
    check_refusal(p, elapsed, f"{label} / FIFO beside the output")
    assert p.returncode == 2
    assert stat.S_ISFIFO(os.lstat(tmp_path / "out.json").st_mode)
    assert not (tmp_path / "out.exr").exists()


@pytest.mark.parametrize("kind", ["/dev/zero", "fifo", "directory"])
@pytest.mark.parametrize("label", ["pathtracer", "photon_count"])
def test_non_regular_resume_refused(tmp_path, label, kind):
    """--resume /dev/zero used to read forever (ignoring SIGTERM), a FIFO to block."""
    if not available(label):
        pytest.skip(f"{label} not built")
    prefix, extra, out_flag = INVOCATIONS[label]
    src = pathlib.Path("/dev/zero") if kind == "/dev/zero" else special_file(tmp_path, kind, "partial.exr")
    out = tmp_path / "out.exr"
    out.write_bytes(b"precious")
    argv = [str(TOOLS[prefix[0]])] + prefix[1:] + [str(REPO / "scenes" / "paper_like.json")] + extra
    p, elapsed = run(argv + ["--resume", str(src), out_flag, str(out)])
    check_refusal(p, elapsed, f"{label} / --resume {kind}")
    assert p.returncode == 2
    assert "regular file" in p.stderr
    assert out.read_bytes() == b"precious"


def test_stiff_density_renders_finite(tmp_path):
    """Exponential density of scale height 1e-300: `narrowbeam render --method proposed`
    wrote an all-NaN image and exited 0 (inf density times zero transmittance). Now
    every method takes the thin-layer limit: exit 0 and a finite image."""
    if not available("narrowbeam render"):
        pytest.skip("narrowbeam not built")

    def mutate(s):
        s["medium"]["density"] = {"type": "exponential", "rho0": 1.0, "scale_height": 1e-300, "axis": [0, 1, 0]}
        s["camera"]["width"], s["camera"]["height"] = 24, 16

    scene = scene_with(tmp_path, mutate)
    for method in ("single", "direct", "proposed"):
        out = tmp_path / f"render_{method}.exr"
        p = subprocess.run([str(TOOLS["narrowbeam"]), "render", str(scene), "--method", method, "--out", str(out),
                            "--quiet"], capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
        assert p.returncode == 0, (method, p.stderr)
        assert out.is_file() and not (tmp_path / f"render_{method}.nonfinite.exr").exists()


def test_nonfinite_output_is_an_error(tmp_path):
    """No tool exits 0 with non-finite output. A path tracer resume file whose
    (range-checked) state bits of one pixel spell a NaN makes the resumed image
    non-finite: exit 3, one line naming the count and the channel, the old output
    untouched, the image kept as OUT.nonfinite.exr."""
    exe = need("pathtracer")
    # The resume state is in the EXR's second part, which the OpenEXR 3.2 Python
    # binding cannot read: the file is edited through the beamshaft module's
    # read_exr/write_exr (core/util/image.h, the tools' own reader and writer).
    sys.path.insert(0, str(pathlib.Path(exe).parent.parent / "python"))
    bs = pytest.importorskip("beamshaft", reason="beamshaft module not built in BS_BUILD_DIR/python")
    scene = scene_with(tmp_path, lambda s: s["camera"].update({"width": 8, "height": 6}))
    first = tmp_path / "first.exr"
    common = [str(exe), str(scene), "--seed", "3", "--quiet"]
    assert subprocess.run(common + ["--spp", "2", "--out", str(first)], capture_output=True, timeout=120).returncode == 0
    img = bs.read_exr(first)
    # The first moment of pixel 0 of 'medium' as the double 0x7FF8000000000000 (a
    # quiet NaN), in the film's three 21-bit floats: 0x7FF8000000000000 >> 42 = 2096640.
    for k, v in ((0, 2096640.0), (1, 0.0), (2, 0.0)):
        plane = img.channels[f"pt.state.medium.s1.{k}"].copy()
        plane[0, 0] = v
        img.channels[f"pt.state.medium.s1.{k}"] = plane
    corrupt = tmp_path / "corrupt.exr"
    bs.write_exr(corrupt, img)
    out = tmp_path / "render.exr"
    out.write_bytes(b"precious")
    p = subprocess.run(common + ["--spp", "4", "--resume", str(corrupt), "--out", str(out)], capture_output=True,
                       text=True, timeout=120, stdin=subprocess.DEVNULL)
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    assert p.returncode == 3, p.stderr
    assert len(lines) == 1, lines
    assert "non-finite" in lines[0] and "'medium'" in lines[0], lines[0]
    assert out.read_bytes() == b"precious"
    assert (tmp_path / "render.nonfinite.exr").is_file()
    assert not (tmp_path / "render.png").exists()
