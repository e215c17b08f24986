"""Template of an outside method: your renderer as a method of a compare sweep.

compare runs it once per job (docs/sweep-format.md, "Outside methods"), as
scenes/outside_example.json says:

    python outside_method.py SCENE.json OUT.exr BUDGET

SCENE.json is the job's effective scene (docs/scene-format.md): the camera,
medium, phase function and beams to render. OUT.exr must hold the image of
the scene's camera, height x width, row 0 at the top, each pixel the mean
radiance over its area (W / (m^2 sr) per unit beam power), in a float
channel (here "Y", which the sweep names as the method's "channel"). The
string attribute beamshaft:wall_time_s is the run time compare records (and
beamshaft:preprocess_s the pre-process, timed apart), so time your render,
not Python's start-up or the file writing. A program that writes no time is
timed whole, less the measured start-up of its interpreter, and its rows say so.

Replace render() with your method. As shipped it runs beamshaft's own
proposed renderer with BUDGET ray-march steps, so the example runs as is and
its rows must match those of the built-in "proposed".
"""
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from reports.exr import read_exr, write_exr  # noqa: E402


def render(scene: dict, scene_path: str, budget: int):
    """The image of scene["camera"] as a (height, width) float array, and the
    render's own run and pre-process seconds (None: time it around the call).

    The shipped body runs a second program, so it takes the times that
    program measured of its own render: timing the subprocess would count its
    start-up (about 0.2 s), 10-500x the render itself. It asks for the
    fastest of 5 renders after a warm-up, as compare times its own fast
    methods; a renderer of your own in this process can do the same."""
    build = pathlib.Path(os.environ.get("BS_BUILD_DIR", REPO / "build"))
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "nb.exr")
        steps = ["--set", f"narrowbeam.steps={budget}"] if budget > 0 else []
        subprocess.run([str(build / "narrowbeam" / "narrowbeam"), "render", scene_path, "--method", "proposed",
                        "--out", out, "--quiet", "--timing-repeats", "5", *steps], check=True)
        nb = read_exr(out)
        return nb.channel("medium"), float(nb.meta["wall_time_s"]), float(nb.meta["preprocess_s"])


def main(argv):
    if len(argv) != 4:
        sys.exit("usage: outside_method.py SCENE.json OUT.exr BUDGET")
    scene_path, out, budget = argv[1], argv[2], int(argv[3])
    scene = json.loads(pathlib.Path(scene_path).read_text())
    t0 = time.perf_counter()
    image, seconds, preprocess = render(scene, scene_path, budget)
    if seconds is None:  # a render() that times nothing itself: the call, Python's start-up left out
        seconds, preprocess = time.perf_counter() - t0, 0.0
    cam = scene["camera"]
    if image.shape != (cam["height"], cam["width"]):
        sys.exit(f"rendered {image.shape}, the camera is {cam['height']} x {cam['width']}")
    write_exr(out, {"Y": image}, {"wall_time_s": f"{seconds:.9g}", "preprocess_s": f"{preprocess:.9g}"})


if __name__ == "__main__":
    main(sys.argv)
