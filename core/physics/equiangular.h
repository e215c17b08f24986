#pragma once
// The equiangular parametrisation of a ray about a point p (Kulla & Fajardo
// 2012): t = delta + h tan(theta), theta the angle at p measured from the
// foot point (the ray's point nearest p), in (-pi/2, pi/2). It removes the
// 1/|x - p|^2 of a point source: the path tracer samples distances with it
// (pathtracer/distance_samplers.h) and narrowbeam integrates single
// scattering in theta (narrowbeam/render/single_scatter.h). Lengths in the
// scene's unit, angles in radians; the ray's direction is unit.
#include <cmath>

#include "core/util/math.h"

namespace bs {

struct EquiangularFrame {
  double delta = 0;  // ray parameter of the foot point
  double h = 0;      // distance of p from the ray's line (0 when p is on it: the caller floors or abstains)
  Vec3 foot;         // foot point - p, of length h

  static EquiangularFrame about(const Ray& r, const Vec3& p) {
    EquiangularFrame e;
    e.delta = dot(p - r.o, r.d);
    e.foot = r.at(e.delta) - p;
    e.h = length(e.foot);
    return e;
  }
  double theta(double t) const { return std::atan2(t - delta, h); }
  double t_of(double theta) const { return delta + h * std::tan(theta); }
  double dt_dtheta(double theta) const {
    const double c = std::cos(theta);
    return h / (c * c);
  }
};

}  // namespace bs
