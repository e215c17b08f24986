"""beamshaft from Python: scenes, every method, EXRs and the result-row metrics.

The work is done by the same C++ code the command-line tools run (the module
``beamshaft._core``); this file only turns its results into numpy arrays.

    import beamshaft as bs
    scene = bs.load_scene("scenes/paper_like.json", set=["camera.width=64", "camera.height=48"])
    img = bs.run(scene, "proposed", kind="image")
    ref = bs.run(scene, "pathtracer", samples=16, seed=1)
    print(bs.score(img, ref)["error"])

Arrays are float32 of shape (height, width), row 0 at the top; for Psi
outputs a row is a z bin and a column an r bin (core/util/image.h, core/scene/scene.h).
A channel ``X`` may have ``X.var``, the variance of its mean.
"""
from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass, field
from typing import Callable, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core

__all__ = ["Scene", "Output", "Interrupted", "InputError", "load_scene", "methods", "run", "read_exr",
           "write_exr", "score", "metrics", "code_version"]

InputError = _core.InputError  # a ValueError whose message is the C++ parser's / tool's
code_version: str = _core.code_version

PathLike = Union[str, "os.PathLike[str]"]


class Scene:
    """A validated scene: the C++ parser's result (core/scene/scene.h).

    ``effective`` is the scene after overrides with every default filled in
    (what every output records); ``derived`` the derived physical values."""

    def __init__(self, native: "_core.Scene"):
        self._native = native

    @property
    def source(self) -> str:
        return self._native.source

    @property
    def effective(self) -> dict:
        return json.loads(self._native.effective_json)

    @property
    def derived(self) -> dict:
        return json.loads(self._native.derived_json)

    def with_overrides(self, set: Sequence[str]) -> "Scene":
        """A new scene: this one's effective scene with more ``--set`` overrides."""
        return load_scene(self.effective, set=set, base_dir=self._native.base_dir, source=self.source)

    def __repr__(self) -> str:
        return f"beamshaft.Scene({self.source!r})"


def load_scene(scene: Union[PathLike, Mapping], set: Sequence[str] = (), *, base_dir: Optional[PathLike] = None,
               source: Optional[str] = None) -> Scene:
    """Loads and validates a scene file, or a dict in the scene format.

    ``set``: overrides as the tools' ``--set`` takes them ("a.b.0.c=value").
    For a dict, relative paths in it (meshes) resolve against ``base_dir``
    (default: the current folder). Raises InputError with the C++ message."""
    overrides = [str(s) for s in ([set] if isinstance(set, str) else set)]
    if isinstance(scene, Mapping):
        text = json.dumps(scene)
        return Scene(_core.parse_scene(text, source or "<dict>", os.fspath(base_dir or os.getcwd()), overrides))
    return Scene(_core.load_scene(os.fspath(scene), overrides))


def methods() -> dict:
    """{"image": [...], "psi": [...]}: the methods this build can run."""
    out: dict = {"image": [], "psi": []}
    for kind, name, _unit in _core.methods():
        out[kind].append(name)
    return out


@dataclass
class Output:
    """One output: channels as arrays and the metadata every output carries.

    Run results also carry ``kind``, ``method``, ``samples`` (what was done),
    the wall times and whether the run was interrupted."""

    channels: dict
    meta: dict = field(default_factory=dict)
    kind: str = ""
    method: str = ""
    samples: int = 0
    run_seconds: float = 0.0
    preprocess_seconds: float = 0.0
    interrupted: bool = False

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]

    def __contains__(self, name: str) -> bool:
        return name in self.channels

    def var(self, name: str) -> Optional[np.ndarray]:
        """The variance of the mean of channel ``name`` (None for a deterministic method)."""
        return self.channels.get(name + ".var")

    @property
    def value_channel(self) -> str:
        """The channel compare scores: "psi" for Psi outputs, "medium" for images."""
        kind = self.kind or ("psi" if "psi" in self.channels else "image")
        return "psi" if kind == "psi" else "medium"

    @property
    def shape(self) -> tuple:
        return next(iter(self.channels.values())).shape if self.channels else (0, 0)

    def meta_json(self, key: str):
        """A metadata entry that holds JSON (scene, derived, grid, moments ...), parsed."""
        return json.loads(self.meta[key])


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a run. ``result`` holds what was done (as the tools write
    it after SIGINT), with ``result.samples`` the true sample count."""

    def __init__(self, result: Output):
        super().__init__(f"interrupted after {result.samples} samples")
        self.result = result


def _output(image, **kw) -> Output:
    width, height, names, planes, meta = image
    return Output(channels=dict(zip(names, planes)), meta=dict(meta), **kw)


def _progress_sink(progress) -> Optional[Callable[[str, bool], None]]:
    if progress is None or progress is False:
        return None
    if callable(progress):
        return lambda line, final: progress(line)
    # Text that works in a notebook and a terminal: "\r" redraws the bar line.
    def sink(line: str, final: bool) -> None:
        stream = sys.stderr
        stream.write("\r" + line + ("\n" if final else ""))
        stream.flush()
    return sink


def _kind_of(name: str, kind: Optional[str]) -> str:
    if kind:
        return kind
    have = [k for k, names in methods().items() if name in names]
    if len(have) == 1:
        return have[0]
    if not have:
        raise InputError(f"method '{name}' does not exist in this build (available: {methods()})")
    raise InputError(f"method '{name}' exists for kinds {have}: pass kind='image' or kind='psi'")


def run(scene: Union[Scene, PathLike, Mapping], method: str, *, kind: Optional[str] = None, seed: int = 1,
        samples: int = 0, time_limit: float = 0.0, threads: int = 0, options: Optional[Mapping] = None,
        progress: Union[bool, Callable[[str], None], None] = True) -> Output:
    """Runs one method on a scene, as its tool does, into arrays.

    method: "pathtracer" (image), "photon_count" (psi), or "single",
    "direct", "proposed" with kind "image" (the renderers) or "psi" (the Psi
    models). samples: the budget in the method's unit (spp, photons, steps
    per view ray, or for the Psi models axis samples, written to the scene's
    narrowbeam.axis_samples as compare does; 0 = the tool's default / the
    scene's value). options: the tool's own
    options — pathtracer: strategies, max_depth, rr_depth, line_splats,
    light_paths, guide_light, guide_camera, guide_fraction, guide_paths;
    photon_count: tally ("psi,orders,direct,moments" or "all").
    progress: True prints the tools' progress bar to sys.stderr (a notebook
    shows it); a callable receives each line; False/None is quiet.
    Same seed and budget give bit-identical arrays for any thread count, and
    equal the tool's EXR. Ctrl-C raises Interrupted with the partial result."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    kind = _kind_of(method, kind)
    units = {(k, n): u for k, n, u in _core.methods()}
    if samples and units.get((kind, method)) == "axis_samples":  # compare/methods.cpp: the budget is a scene field
        scene = scene.with_overrides([f"narrowbeam.axis_samples={int(samples)}"])
        samples = 0
    opts = json.dumps(dict(options)) if options else ""
    r = _core.run(scene._native, kind, method, int(seed), int(threads), int(samples), float(time_limit), opts,
                  _progress_sink(progress))
    out = _output(r.image, kind=kind, method=method, samples=int(r.samples_done), run_seconds=r.run_seconds,
                  preprocess_seconds=r.preprocess_seconds, interrupted=bool(r.interrupted))
    if r.python_interrupt:
        raise Interrupted(out)
    return out


def read_exr(path: PathLike) -> Output:
    """Reads a beamshaft EXR (every channel and the beamshaft metadata)."""
    return _output(_core.read_exr(os.fspath(path)))


def _planes(channels: Mapping) -> tuple:
    names = [str(n) for n in channels]
    planes = [np.ascontiguousarray(channels[n], dtype=np.float32) for n in channels]
    if not planes:
        raise InputError("an image needs at least one channel")
    for n, p in zip(names, planes):
        if p.ndim != 2:
            raise InputError(f"channel '{n}': a 2-d array (height, width) is needed, not shape {p.shape}")
    return names, planes


def write_exr(path: PathLike, image: Union[Output, Mapping], meta: Optional[Mapping] = None) -> None:
    """Writes an EXR as the tools do (float32, core/util/image.h's layout, metadata as beamshaft:<key>;
    written to a temporary and renamed when verified). image: an Output or a
    dict of channel name -> 2-d array."""
    channels = image.channels if isinstance(image, Output) else image
    m = dict(image.meta) if isinstance(image, Output) else {}
    m.update({str(k): str(v) for k, v in (meta or {}).items()})
    names, planes = _planes(channels)
    h, w = planes[0].shape
    _core.write_exr(os.fspath(path), w, h, names, planes, m)


def _metrics_spec(spec: Optional[Mapping]) -> str:
    return json.dumps(dict(spec)) if spec else ""


def score(candidate: Output, reference: Output, *, kind: Optional[str] = None, channel: Optional[str] = None,
          metrics: Optional[Mapping] = None, maps: bool = False):
    """The metrics of a compare result row (compare score): candidate's value
    channel against the reference's ("medium" for images, "psi" for Psi grids),
    with the noise of both taken out where the variances are there.

    Returns the row as a dict (error, error_lo, error_hi, resolved, rel_rms,
    rel_mse, ...; docs/compare-output.md); with maps=True also an Output with
    the per-element maps error, rel_error, z, scored. metrics: the sweep's
    "metrics" settings (psi_axis_radius, floor_fraction, ...)."""
    rn, rp = _planes(reference.channels)
    cn, cp = _planes(candidate.channels)
    h, w = rp[0].shape
    if cp[0].shape != (h, w):
        raise InputError(f"the candidate is {cp[0].shape[1]} x {cp[0].shape[0]}, the reference {w} x {h}")
    text, map_image = _core.score(w, h, rn, rp, dict(reference.meta), cn, cp, dict(candidate.meta), kind or "",
                                  channel or "", _metrics_spec(metrics))
    row = json.loads(text)
    return (row, _output(map_image)) if maps else row


def metrics(x: np.ndarray, ref: np.ndarray, *, x_var: Optional[np.ndarray] = None,
            ref_var: Optional[np.ndarray] = None, kind: str = "image", psi_dr: float = 0.0,
            metrics: Optional[Mapping] = None) -> dict:
    """The result-row metrics of two arrays (compare/metrics.h), optionally
    with their variances. kind "psi" leaves out the bins at the axis as compare
    does; psi_dr is the grid's r bin width for that rule (0: by bin count)."""
    def image(v, var, scene_psi):
        ch = {"psi" if kind == "psi" else "medium": v}
        if var is not None:
            ch[next(iter(ch)) + ".var"] = var
        meta = {}
        if scene_psi:
            meta["scene"] = json.dumps({"psi": {"r_max": psi_dr * np.shape(v)[1], "nr": np.shape(v)[1]}})
        return Output(channels=ch, meta=meta, kind=kind)
    return score(image(x, x_var, False), image(ref, ref_var, kind == "psi" and psi_dr > 0), kind=kind,
                 metrics=metrics)
