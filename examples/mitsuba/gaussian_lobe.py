"""The Gaussian lobe exp(-theta^2 / (4 B)) on the sphere, in double precision.

beamshaft uses this lobe twice (docs/scene-format.md): as the paper's phase
function (Eq. 12, "gaussian", width B) and as the radiant intensity profile of
a beam light (width B_l). Both are normalised over the whole sphere:

    f(theta) = exp(-theta^2 / (4 B)) / N(B),
    N(B) = 2 pi int_0^pi exp(-theta^2 / (4 B)) sin(theta) dtheta,

theta in [0, pi] the angle from the lobe's axis (for the phase function, the
angle between the propagation directions before and after scattering).

Sampling draws theta from the truncated Rayleigh density
q(theta) = theta exp(-theta^2/(4B)) / (2B c) on [0, pi], c = 1 - exp(-pi^2/(4B)),
whose inverse CDF is closed form. Its solid-angle pdf is q / (2 pi sin theta),
so a sample's weight f / pdf = 2 pi sin(theta) / theta * 2 B c / N(B) is
exact (bounded by its value at theta = 0) though not 1: this sampler is exact,
not perfect importance sampling. Plain Python floats (binary64): Mitsuba's
scalar variants are float32, so the plugins convert at the boundary.
"""
from __future__ import annotations

import math

import numpy as np

B_MIN = 1e-6  # rad^2: narrower lobes are refused (float32 directions resolve ~1e-7 rad; docs/mitsuba.md)
B_MAX = 1000.0  # rad^2: the scene format's upper limit

_GL_X, _GL_W = np.polynomial.legendre.leggauss(64)


def normalisation(B: float) -> float:
    """N(B) (sr) by Gauss-Legendre quadrature: independent of beamshaft's own
    evaluation, so that agreeing renders check both. The integrand is cut at
    theta = min(pi, 14 sqrt(B)) where exp(-theta^2/(4B)) < 1e-21, and the
    interval split in 16 panels of 64 nodes (exact to rounding for any B)."""
    if not (B_MIN <= B <= B_MAX):
        raise ValueError(f"B must be in [{B_MIN}, {B_MAX}], got {B}")
    top = min(math.pi, 14.0 * math.sqrt(B))
    edges = np.linspace(0.0, top, 17)
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        t = 0.5 * (b - a) * _GL_X + 0.5 * (a + b)
        total += 0.5 * (b - a) * float(np.sum(_GL_W * np.exp(-t * t / (4.0 * B)) * np.sin(t)))
    return 2.0 * math.pi * total


class Lobe:
    """One normalised Gaussian lobe of width B (rad^2); angles in radians."""

    def __init__(self, B: float):
        self.B = float(B)
        self.N = normalisation(self.B)
        self.c = -math.expm1(-math.pi ** 2 / (4.0 * self.B))  # the truncated Rayleigh's mass on [0, pi]

    def eval(self, theta: float) -> float:
        """f(theta), 1/sr."""
        return math.exp(-theta * theta / (4.0 * self.B)) / self.N

    def sample_theta(self, u: float) -> float:
        """theta from q by inversion, u in [0, 1)."""
        return math.sqrt(-4.0 * self.B * math.log1p(-u * self.c))

    def pdf(self, theta: float) -> float:
        """The sampler's solid-angle pdf (1/sr) at theta."""
        s = math.sin(theta)
        if s <= 0.0:
            return 0.0 if theta > 0.0 else 1.0 / (4.0 * math.pi * self.B * self.c)
        return theta * math.exp(-theta * theta / (4.0 * self.B)) / (2.0 * self.B * self.c) / (2.0 * math.pi * s)


def angle_between(a, b) -> float:
    """The angle between unit vectors a and b (radians), accurate near 0 and pi
    (2 atan2(|a - b|, |a + b|), not acos of the dot product)."""
    dx, dy, dz = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    sx, sy, sz = a[0] + b[0], a[1] + b[1], a[2] + b[2]
    return 2.0 * math.atan2(math.sqrt(dx * dx + dy * dy + dz * dz), math.sqrt(sx * sx + sy * sy + sz * sz))
