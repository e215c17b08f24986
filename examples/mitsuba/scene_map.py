"""A beamshaft scene (docs/scene-format.md, the effective scene) as a Mitsuba 3 scene dict.

to_mitsuba(scene, spp) returns the dict for mi.load_dict, or raises
Unmappable naming the first feature that has no exact Mitsuba counterpart
here (docs/mitsuba.md lists them and why). The plugins (plugins.register())
must be registered before the dict is loaded.

What maps, and how:
  medium    constant density rho: Mitsuba "homogeneous" with
            sigma_t = rho sigma_t, albedo = sigma_s / sigma_t, everywhere
            (the camera's medium, no shape bounding it: beamshaft's medium is
            unbounded); grey, so every RGB channel carries the same value
  phase     gaussian -> "beamshaft_gaussian" (plugin), henyey_greenstein ->
            Mitsuba "hg" (same g sign: g > 0 scatters forward), isotropic ->
            "isotropic"
  beams     each -> "beamshaft_beam" (plugin): a point with the Gaussian
            intensity profile, power in W
  camera    "perspective", to_world = look_at(position, look_at, up),
            fov_axis "y" (beamshaft's fov_deg is vertical), the film's box
            filter of radius 0.5 (a pixel = the mean over its area), near
            clip 1e-6 of the scene size (beamshaft's camera rays start at the
            pinhole), far clip beyond any non-negligible transmittance
  integrator "volpath", unlimited depth (beamshaft's path tracer stops at
            1024 events, an unreachable depth here), wrapped in "moment" for
            the per-pixel second moment of the samples
"""
from __future__ import annotations

import math

import gaussian_lobe

# width_deg -> B for the lobe exp(-theta^2/(4B)) (docs/scene-format.md, "Angular widths")
_WIDTH_TO_B = {
    "rms": lambda w: w * w / 4.0,
    "hwhm": lambda w: w * w / (4.0 * math.log(2.0)),
    "fwhm": lambda w: w * w / (16.0 * math.log(2.0)),
    "sigma": lambda w: w * w / 2.0,
}


class Unmappable(ValueError):
    """A scene feature this mapping cannot reproduce exactly."""


def lobe_width(block: dict, key: str, where: str) -> float:
    """B (rad^2) of a phase or beam block given as B / B_l or width_deg + width_definition."""
    if key in block:
        return float(block[key])
    w = math.radians(float(block["width_deg"]))
    return _WIDTH_TO_B[block["width_definition"]](w)


def medium_coefficients(medium: dict) -> tuple[float, float]:
    """(sigma_t, albedo) at the constant density: sigma_t in 1/length."""
    if "sigma_t" in medium:
        sigma_t, albedo = float(medium["sigma_t"]), float(medium["albedo"])
    else:
        s, a = float(medium["sigma_s"]), float(medium["sigma_a"])
        sigma_t, albedo = s + a, s / (s + a)
    density = medium.get("density", {"type": "constant"})
    if density.get("type", "constant") != "constant":
        raise Unmappable(f"medium.density.type '{density['type']}': only a constant density maps exactly "
                         "(a table or exponential profile would need a voxel grid, an approximation)")
    if "slab" in medium:
        raise Unmappable("medium.slab: a bounded medium is not mapped (it would need a bounding shape and "
                         "a camera-medium switch at its faces)")
    return sigma_t * float(density.get("rho", 1.0)), albedo


def _checked_width(B: float, where: str) -> float:
    if B == 0.0:
        raise Unmappable(f"{where}: B_l = 0 (a pencil beam) is a delta in angle and position, which no "
                         "Mitsuba path can reach by next-event estimation or by hitting it")
    if not (gaussian_lobe.B_MIN <= B <= gaussian_lobe.B_MAX):
        raise Unmappable(f"{where}: width {B:g} rad^2 is outside [{gaussian_lobe.B_MIN:g}, "
                         f"{gaussian_lobe.B_MAX:g}] (below it, narrower than Mitsuba's float32 directions resolve)")
    return B


def phase_dict(phase: dict) -> dict:
    t = phase["type"]
    if t == "gaussian":
        return {"type": "beamshaft_gaussian", "B": _checked_width(lobe_width(phase, "B", "phase"), "phase")}
    if t == "henyey_greenstein":
        return {"type": "hg", "g": float(phase["g"])}
    if t == "isotropic":
        return {"type": "isotropic"}
    raise Unmappable(f"phase.type '{t}' is not mapped")


def _look_at(cam: dict):
    import mitsuba as mi

    return mi.ScalarTransform4f().look_at(origin=[float(c) for c in cam["position"]],
                                          target=[float(c) for c in cam["look_at"]],
                                          up=[float(c) for c in cam.get("up", [0.0, 1.0, 0.0])])


def scene_size(scene: dict) -> float:
    """A length covering the camera and the beams' sources (for the clip distances)."""
    pts = [scene["camera"]["position"], scene["camera"]["look_at"]] + [b["position"] for b in scene["beams"]]
    return max(1.0, max(abs(float(c)) for p in pts for c in p))


def to_mitsuba(scene: dict, spp: int, max_scatter: int = -1) -> dict:
    """max_scatter: scattering events per path, -1 = unlimited (1 = single
    scattering, as beamshaft's path tracer's --max-depth 1: Mitsuba's
    max_depth counts the camera segment too)."""
    if "camera" not in scene:
        raise Unmappable("the scene has no camera (this method renders images only)")
    if scene.get("geometry"):
        raise Unmappable("geometry: opaque shapes are not mapped (the medium would need interior/exterior "
                         "assignments at every surface); only shape-free scenes map")
    if max_scatter != -1 and max_scatter < 1:
        raise ValueError(f"max_scatter must be -1 or >= 1, got {max_scatter}")
    max_depth = -1 if max_scatter == -1 else max_scatter + 1
    sigma_t, albedo = medium_coefficients(scene["medium"])
    cam = scene["camera"]
    size = scene_size(scene)
    # far clip: 60 optical depths leave exp(-60) ~ 1e-26 of any radiance; never less than the scene
    far = max(100.0 * size, 60.0 / sigma_t if sigma_t > 0 else 1e30)
    medium = {"type": "homogeneous", "sigma_t": sigma_t, "albedo": albedo, "phase": phase_dict(scene["phase"])}
    d = {
        "type": "scene",
        "integrator": {"type": "moment", "nested": {"type": "volpath", "max_depth": max_depth}},
        "sensor": {
            "type": "perspective", "fov": float(cam["fov_deg"]), "fov_axis": "y",
            "near_clip": 1e-6 * size, "far_clip": min(far, 1e30),
            "to_world": _look_at(cam), "medium": medium,
            "sampler": {"type": "independent", "sample_count": int(spp)},
            "film": {"type": "hdrfilm", "width": int(cam["width"]), "height": int(cam["height"]),
                     "rfilter": {"type": "box"}, "pixel_format": "rgb", "sample_border": False},
        },
    }
    for i, b in enumerate(scene["beams"]):
        B_l = _checked_width(lobe_width(b, "B_l", f"beams.{i}"), f"beams.{i}")
        d[f"beam{i}"] = {"type": "beamshaft_beam", "position": [float(c) for c in b["position"]],
                         "direction": [float(c) for c in b["direction"]], "B_l": B_l,
                         "power": float(b.get("power", 1.0))}
    return d
