"""Mitsuba 3 plugins for beamshaft's Gaussian phase function and Gaussian beam light.

register() adds, for the active scalar variant,
  phase   "beamshaft_gaussian"  {"B": rad^2}
  emitter "beamshaft_beam"      {"position", "direction" (unit), "B_l" (rad^2), "power" (W)}
with the definitions of docs/scene-format.md (the lobe: gaussian_lobe.py).

Direction conventions. Mitsuba's mi.wi points away from the scattering point,
back along the path that arrived (for a camera path: towards the camera), and
wo is the other direction of the pair. beamshaft's theta is the angle between
the propagation directions before and after scattering, so here
theta = angle(-wi, wo); the lobe is symmetric in the pair, so the same holds
for radiance and importance transport. The beam light is a point at
`position` with intensity I(w) = power f_{B_l}(angle(w, direction)) (W/sr),
w the emitted direction; seen from a point x, w = (x - position)/|x - position|.

The arithmetic is in binary64 on Python floats and rounded to float32 only
where Mitsuba takes the result.
"""
from __future__ import annotations

import math

import mitsuba as mi

from gaussian_lobe import Lobe, angle_between


def _unit(v):
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    n = math.sqrt(x * x + y * y + z * z)
    return (x / n, y / n, z / n)


def _basis(n):
    """Two unit vectors completing the unit n to an orthonormal frame (Duff et al. 2017)."""
    sign = math.copysign(1.0, n[2])
    a = -1.0 / (sign + n[2])
    b = n[0] * n[1] * a
    return (1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]), (b, sign + n[1] * n[1] * a, -n[1])


class GaussianPhase(mi.PhaseFunction):
    """The paper's phase function (Eq. 12 on the sphere): eval = the lobe,
    sample = the lobe's exact sampler (weight eval/pdf), pdf = that sampler's."""

    def __init__(self, props):
        mi.PhaseFunction.__init__(self, props)
        self.lobe = Lobe(props["B"])
        self.m_flags = mi.PhaseFunctionFlags.Anisotropic

    def _theta(self, mei, wo):
        back = _unit(mei.wi)
        return angle_between((-back[0], -back[1], -back[2]), _unit(wo))

    def sample(self, ctx, mei, sample1, sample2, active=True):
        theta = self.lobe.sample_theta(float(sample2[0]))
        phi = 2.0 * math.pi * float(sample2[1])
        st = math.sin(theta)
        n = _unit(mei.wi)
        n = (-n[0], -n[1], -n[2])  # the propagation direction before scattering: the local z axis
        s, t = _basis(n)
        x, y, z = st * math.cos(phi), st * math.sin(phi), math.cos(theta)
        wo = mi.Vector3f(x * s[0] + y * t[0] + z * n[0], x * s[1] + y * t[1] + z * n[1],
                         x * s[2] + y * t[2] + z * n[2])
        pdf = self.lobe.pdf(theta)
        weight = self.lobe.eval(theta) / pdf if pdf > 0.0 else 0.0
        return wo, mi.Color3f(weight), pdf

    def eval_pdf(self, ctx, mei, wo, active=True):
        theta = self._theta(mei, wo)
        return mi.Color3f(self.lobe.eval(theta)), self.lobe.pdf(theta)

    def to_string(self):
        return f"beamshaft_gaussian[B={self.lobe.B}]"


class GaussianBeam(mi.Emitter):
    """A point light with a Gaussian intensity profile about its axis (delta in
    position, smooth in direction): next-event estimation reaches it from every
    medium point; a path can never hit it."""

    def __init__(self, props):
        mi.Emitter.__init__(self, props)
        self.position = tuple(float(c) for c in props["position"])
        self.direction = _unit(props["direction"])
        self.power = float(props["power"])
        self.lobe = Lobe(props["B_l"])
        self.m_flags = mi.EmitterFlags.DeltaPosition

    def _intensity(self, w) -> float:
        """I(w) in W/sr for an emitted direction w (unit)."""
        return self.power * self.lobe.eval(angle_between(w, self.direction))

    def sample_direction(self, it, sample, active=True):
        p = self.position
        v = (p[0] - float(it.p[0]), p[1] - float(it.p[1]), p[2] - float(it.p[2]))
        dist = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
        ds = mi.DirectionSample3f()
        ds.p = mi.Point3f(*p)
        ds.n = mi.Normal3f(0.0)
        ds.uv = mi.Point2f(0.0)
        ds.time = it.time
        ds.pdf = 1.0
        ds.delta = True
        ds.emitter = self
        if dist <= 0.0:
            ds.d, ds.dist = mi.Vector3f(0.0, 0.0, 1.0), 0.0
            return ds, mi.Color3f(0.0)
        d = (v[0] / dist, v[1] / dist, v[2] / dist)  # from the point towards the light
        ds.d, ds.dist = mi.Vector3f(*d), dist
        radiance_in = self._intensity((-d[0], -d[1], -d[2])) / (dist * dist)  # W/m^2 per unit solid angle at the point
        return ds, mi.Color3f(radiance_in)

    def pdf_direction(self, it, ds, active=True):
        return 0.0

    def eval_direction(self, it, ds, active=True):
        d = _unit(ds.d)
        return mi.Color3f(self._intensity((-d[0], -d[1], -d[2])) / (float(ds.dist) ** 2))

    def eval(self, si, active=True):
        return mi.Color3f(0.0)

    def sample_ray(self, time, sample1, sample2, sample3, active=True):
        raise NotImplementedError("beamshaft_beam: light tracing is not implemented (volpath does not need it)")

    def bbox(self):
        return mi.ScalarBoundingBox3f(mi.ScalarPoint3f(*self.position))

    def to_string(self):
        return f"beamshaft_beam[position={self.position}, direction={self.direction}, B_l={self.lobe.B}]"


def register() -> None:
    mi.register_phase("beamshaft_gaussian", lambda props: GaussianPhase(props))
    mi.register_emitter("beamshaft_beam", lambda props: GaussianBeam(props))
