#include "core/physics/medium.h"

#include <cmath>

namespace bs {

double Medium::column(const Ray& r, double t0, double t1) const {
  if (!(t1 > t0)) return 0.0;
  // Homogeneous: what the general path computes (0.5 (rho0 + rho0) len), without it.
  if (density.homogeneous()) {
    const double len = t1 - t0;
    if (std::isinf(len)) return density.rho0 > 0 ? kInf : 0.0;  // as the general path: rho0 * inf is NaN for rho0 = 0
    return density.rho0 * len;
  }
  const double mu = dot(r.d, density.axis);
  return density.column(dot(r.o, density.axis) + mu * t0, mu, t1 - t0);
}

double Medium::distance_for_optical_depth(const Ray& r, double tau) const {
  if (!(sigma_t > 0)) return kInf;
  if (density.homogeneous()) {  // the general path's unbounded constant piece, without it
    const double target = tau / sigma_t;
    if (target <= 0) return 0.0;
    return density.rho0 > 0 ? target / density.rho0 : kInf;
  }
  return density.invert_column(dot(r.o, density.axis), dot(r.d, density.axis), tau / sigma_t);
}

double Medium::sample_free_flight(const Ray& r, double u) const {
  return distance_for_optical_depth(r, -std::log1p(-u));
}

}  // namespace bs
