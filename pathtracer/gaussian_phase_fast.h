#pragma once
// The Gaussian phase function (core/physics/gaussian_lobe.h) as the path tracer
// evaluates it: the same lobe, sampled by the lobe's exact sampler, but eval()
// without acos (issue 19.5: the phase value is taken at every join and
// connection). Conventions as core/physics/phase.h: wi, wo directions of propagation.
//
// theta^2 from the chords of unit vectors a, b: x = |a - b|^2 = 4 sin^2(theta/2)
// and y = |a + b|^2 = 4 cos^2(theta/2), through
//   H(z) = asin(sqrt(z)/2) / (sqrt(z)/2),  z in [0, 1],
// analytic for |z| < 4, approximated by one degree-12 polynomial (the
// Chebyshev economisation on [0, 1] of its Taylor series, computed in exact
// rationals by fit_theta2.py: truncation 1.6e-17, below a double's rounding):
//   x <= 1 (theta <= pi/3):   theta^2 = x H(x)^2           (no square root)
//   y <= 1 (theta >= 2pi/3):  theta = pi - sqrt(y) H(y)
//   between:                  theta = pi/2 - mu H(4 mu^2), mu = 1 - x/2 in (-1/2, 1/2)
// Stated bound (tests/pathtracer/test_phase_fast.cpp measures it over the
// whole range, mu = 1 and mu = -1 included): |theta^2 - exact| <= 2e-15
// theta^2 (relative, as a function of the chords; measured 9.7e-16, the
// margin for other rounding, e.g. with or without fused multiply-adds). The
// lobe's value exp(-theta^2/(4B)) then differs from the exact one by a
// relative theta^2/(4B) 2e-15 <= 1.5e-12 wherever it is not below the double range,
// so the sampler (exact) and eval/pdf agree to that: the triplet stays
// consistent, as with acos, whose own rounding near mu = +-1 is worse.
#include <memory>

#include "core/physics/gaussian_lobe.h"
#include "core/physics/phase.h"

namespace bs::pt {

// H(z) = asin(sqrt(z)/2) / (sqrt(z)/2) for z in [0, 1] (Horner, relative error ~1 ulp).
inline double asin_ratio(double z) {
  constexpr double c[13] = {1.0,
                            0.0416666666666621,
                            0.004687500000253036,
                            0.0006975446373627457,
                            0.00011867953231052793,
                            2.184739902655834e-05,
                            4.238273917368648e-06,
                            8.473527727926737e-07,
                            1.858776716437088e-07,
                            2.4722501177899642e-08,
                            1.8732449256952238e-08,
                            -3.906354057503269e-09,
                            1.908024568753343e-09};
  // Estrin's scheme: a shorter dependency chain than Horner's.
  const double z2 = z * z, z4 = z2 * z2, z8 = z4 * z4;
  const double p01 = c[0] + c[1] * z, p23 = c[2] + c[3] * z, p45 = c[4] + c[5] * z, p67 = c[6] + c[7] * z;
  const double p89 = c[8] + c[9] * z, pab = c[10] + c[11] * z;
  const double q0 = p01 + p23 * z2, q1 = p45 + p67 * z2, q2 = p89 + pab * z2;
  return (q0 + q1 * z4) + (q2 + c[12] * z4) * z8;
}

// theta^2 (rad^2) of unit vectors from x = |a - b|^2 and y = |a + b|^2.
inline double theta_sq_from_chords(double x, double y) {
  if (x <= 1) {
    const double h = asin_ratio(x);
    return x * h * h;
  }
  if (y <= 1) {
    const double th = kPi - std::sqrt(y) * asin_ratio(y);
    return th * th;
  }
  const double mu = 1 - 0.5 * x;
  const double th = 0.5 * kPi - mu * asin_ratio(std::min(4 * mu * mu, 1.0));
  return th * th;
}

inline double theta_sq_between(const Vec3& a, const Vec3& b) {
  const Vec3 dm = a - b, dp = a + b;
  return theta_sq_from_chords(dot(dm, dm), dot(dp, dp));
}

// The path tracer's phase function for the scene's: the fast Gaussian where
// the scene's is Gaussian, else null (use the scene's own).
std::unique_ptr<PhaseFunction> make_fast_phase(const PhaseFunction& scene_phase);

}  // namespace bs::pt
