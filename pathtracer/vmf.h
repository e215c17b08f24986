#pragma once
// von Mises-Fisher lobes on the unit sphere, the building block of the
// directional guide (guide_field.h, guided_direction.h):
//   f(w; mu, k) = C(k) exp(k (mu . w - 1)),  C(k) = k / (2 pi (1 - exp(-2 k))),
// a density over solid angle (1/sr), normalised over the sphere; k = 0 is the
// uniform density 1 / (4 pi). Written with exp(k (mu.w - 1)) so that nothing
// overflows for large k. The product of two lobes is a lobe up to a constant
// (f1 f2 = C1 C2 exp(v.w - k1 - k2), v = k1 mu1 + k2 mu2), which is what makes
// sampling the product of the phase function (approximated by a lobe) and a
// learned mixture closed-form.
#include <cmath>

#include "core/util/math.h"

namespace bs::pt {

// C(k), the normalisation of a lobe of concentration k >= 0 (1/sr).
inline double vmf_norm(double k) {
  if (k < 1e-6) return 1.0 / (4 * kPi) * (1 + k);  // C(k) = (1 + k + O(k^2)) / (4 pi)
  return k / (2 * kPi * -std::expm1(-2 * k));
}

struct VmfLobe {
  Vec3 mu{0, 0, 1};  // unit mean direction
  double kappa = 0;  // concentration, >= 0
  double pdf(const Vec3& w) const { return vmf_norm(kappa) * std::exp(kappa * (dot(mu, w) - 1)); }
  // Exact inversion (Jakob 2012): cos theta = 1 + log(u1 + (1 - u1) e^{-2k}) / k.
  Vec3 sample(double u1, double u2) const {
    double c;
    if (kappa < 1e-6) c = 2 * u1 - 1;  // uniform
    else if (kappa < 350) c = std::log1p(u1 * std::expm1(2 * kappa)) / kappa - 1;
    else c = 1 + std::log(std::max(u1, 1e-300)) / kappa;  // e^{2k} overflows; e^{-2k} is 0 beside u1
    c = std::clamp(c, -1.0, 1.0);
    const double s = std::sqrt(std::max(0.0, 1 - c * c)), phi = 2 * kPi * u2;
    return normalize(spherical_direction(Frame(mu), c, s, phi));
  }
};

// Concentration of the lobe with mean cosine g (coth k - 1/k = g), for g in
// [0, 1): the lobe that stands in for a phase function in the product.
inline double vmf_kappa_for_mean_cosine(double g) {
  if (!(g > 1e-4)) return 0.0;
  if (g > 0.999) return 1 / (1 - g);  // coth k - 1/k ~ 1 - 1/k for large k
  double lo = 0, hi = 1e3;
  auto mc = [](double k) { return 1 / std::tanh(k) - 1 / k; };
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mc(mid) < g ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace bs::pt
