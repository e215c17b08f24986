"""The tools' PNG previews as a user asks for them: none, grey, false colour
with a colour bar, and compare score's map PNG beside its EXR. The pixels are
tested in C++ (tests/core/test_preview.cpp); here the command lines."""
import struct
import subprocess

import pytest

from conftest_tools import REPO, need

SCENE = str(REPO / "scenes" / "paper_like.json")
SIZE = ["--set", "camera.width=24", "--set", "camera.height=18"]


def png_header(path):
    """(width, height, colour type) from the IHDR chunk: 0 grey, 2 RGB."""
    b = path.read_bytes()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert b[12:16] == b"IHDR"
    w, h, _depth, colour = struct.unpack(">IIBB", b[16:26])
    return w, h, colour


def tool(label, spp=1):
    if label == "pathtracer":
        return [need("pathtracer"), SCENE, *SIZE, "--spp", str(spp), "--quiet"]
    return [need("narrowbeam"), "render", SCENE, *SIZE, "--method", "proposed", "--quiet"]


@pytest.mark.parametrize("label", ["pathtracer", "narrowbeam render"])
def test_png_none_writes_only_the_exr(tmp_path, label):
    subprocess.run([*tool(label), "--out", str(tmp_path / "a.exr"), "--png", "none"], check=True, cwd=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.exr"]


@pytest.mark.parametrize("label", ["pathtracer", "narrowbeam render"])
def test_preview_styles(tmp_path, label):
    subprocess.run([*tool(label), "--out", str(tmp_path / "g.exr")], check=True)
    assert png_header(tmp_path / "g.png") == (24, 18, 0)  # the default: grey, the image's size
    subprocess.run([*tool(label), "--out", str(tmp_path / "c.exr"), "--png-style", "false-colour",
                    "--png-colour-bar"], check=True)
    w, h, colour = png_header(tmp_path / "c.png")
    assert colour == 2 and w > 24 + 10 and h >= 18  # RGB, the bar on the right
    p = subprocess.run([*tool(label), "--out", str(tmp_path / "x.exr"), "--png-style", "rainbow"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "rainbow" in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_score_map_png_beside_the_exr(tmp_path):
    ref, cand = tmp_path / "ref.exr", tmp_path / "cand.exr"
    subprocess.run([*tool("pathtracer", spp=4), "--out", str(ref), "--png", "none"], check=True)
    subprocess.run([*tool("narrowbeam render"), "--out", str(cand), "--png", "none"], check=True)
    compare = need("compare")
    subprocess.run([compare, "score", str(ref), str(cand), "--map", str(tmp_path / "m.exr")], check=True,
                   capture_output=True)
    w, h, colour = png_header(tmp_path / "m.png")
    assert colour == 2 and w > 3 * 24 and h >= 18  # three panels with their bars
    p = subprocess.run([compare, "score", str(ref), str(cand), "--map", str(tmp_path / "m.png")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "name the EXR" in p.stderr
