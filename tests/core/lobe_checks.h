#pragma once
// Independent references for axially symmetric densities on the sphere (phase
// functions, beam lobes): integrals by adaptive quadrature split at
// breakpoints on the lobe's own scale (so a lobe of width 1e-4 rad is never
// missed), and a chi-square test of sampled directions in (cos theta, phi)
// cells, phi measured in a frame built here (not the sampler's Frame).
#include <functional>
#include <vector>

#include "core/util/math.h"
#include "core/util/rng.h"

namespace bs::test {

// Breakpoints 0 < scale 2^k < pi and pi - scale 2^k, sorted, with 0 and pi.
std::vector<double> lobe_breakpoints(double scale);

// 2 pi int_a^b sin(theta) p(theta) f(theta) dtheta, relative accuracy ~1e-13.
double sphere_integral(const std::function<double(double)>& p, const std::function<double(double)>& f, double a,
                       double b, double scale);
inline double sphere_integral(const std::function<double(double)>& p, double scale) {
  return sphere_integral(p, [](double) { return 1.0; }, 0.0, kPi, scale);
}

// Polar angle edges 0 = e_0 < ... < e_K = pi with roughly equal probability
// under p (by bisection on the reference CDF).
std::vector<double> equal_probability_edges(const std::function<double(double)>& p, double scale, int K);

struct DirectionStats {
  double chi2_p = 1;      // p-value of the (theta, phi) chi-square
  int dof = 0;
  double mean_1mcos = 0, se_1mcos = 0;  // mean and standard error of 1 - cos(theta)
  double mean_t2 = 0, se_t2 = 0;        // mean and standard error of theta^2
};

// Draws n directions with draw(sampler) and tests them against p(theta) about
// axis; theta from angle_between, phi in a Gram-Schmidt frame of the axis.
DirectionStats direction_stats(const std::function<double(double)>& p, double scale, const Vec3& axis,
                               const std::function<Vec3(Sampler&)>& draw, size_t n, uint64_t seed,
                               int n_theta = 40, int n_phi = 8);

// Sidak per-test significance for `count` tests at family-wise alpha.
double sidak_alpha(double alpha, size_t count);

}  // namespace bs::test
