#pragma once
// The scattering medium: per-particle cross sections times a density profile.
// sigma_t = sigma_s + sigma_a (1/length at rho = 1); at a point x the
// coefficients are sigma * rho(x). Optical depth and free-flight sampling are
// exact (closed form), never ray marched.
#include "core/physics/density.h"
#include "core/util/math.h"

namespace bs {

struct Medium {
  double sigma_t = 1.0;  // extinction cross section, 1/length
  double sigma_s = 0.0;  // scattering cross section, 1/length
  double sigma_a = 1.0;  // absorption cross section, 1/length
  DensityProfile density;

  double albedo() const { return sigma_t > 0 ? sigma_s / sigma_t : 0.0; }
  double rho(const Vec3& x) const { return density.rho_at(x); }
  bool homogeneous() const { return density.homogeneous(); }
  // Column density zeta = int rho dt over [t0, t1] of a ray (length).
  double column(const Ray& r, double t0, double t1) const;
  double optical_depth(const Ray& r, double t0, double t1) const { return sigma_t * column(r, t0, t1); }
  double transmittance(const Ray& r, double t0, double t1) const { return std::exp(-optical_depth(r, t0, t1)); }
  // Free flight from r.o: the distance t at which the optical depth reaches
  // tau = -log(1 - u); +inf when the ray escapes (vacuum or zero density beyond).
  double sample_free_flight(const Ray& r, double u) const;
  // The distance at which a given optical depth tau is reached (+inf if never).
  double distance_for_optical_depth(const Ray& r, double tau) const;
};

}  // namespace bs
