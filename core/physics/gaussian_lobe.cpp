#include "core/physics/gaussian_lobe.h"

#include <fmt/format.h>

#include "core/util/error.h"
#include "core/util/quadrature.h"

namespace bs {

GaussianLobe::GaussianLobe(double B) : B_(B) {
  if (!(B >= 1e-12 && B <= 1e3))
    throw InputError(fmt::format("Gaussian lobe width B = {} outside [1e-12, 1e3]", B));
  // The integrand lives on theta ~ sqrt(B); beyond 40 sqrt(B) it is below e^-400.
  const double hi = std::min(kPi, 40.0 * std::sqrt(B));
  auto w = [&](double t) { return std::exp(-t * t / (4.0 * B)); };
  const double n0 = integrate([&](double t) { return w(t) * std::sin(t); }, 0, hi, 1e-14).value;
  const double n1 = integrate([&](double t) { return w(t) * std::sin(t) * std::cos(t); }, 0, hi, 1e-14).value;
  const double n2 = integrate([&](double t) { return w(t) * std::sin(t) * t * t; }, 0, hi, 1e-14).value;
  norm_ = 2.0 * kPi * n0;
  inv_4B_ = 1.0 / (4.0 * B);
  inv_norm_ = 1.0 / norm_;
  mean_cos_ = n1 / n0;
  mean_theta2_ = n2 / n0;
  cdf_scale_ = -std::expm1(-kPi * kPi / (4.0 * B));
}

double GaussianLobe::sample_theta(Sampler& s) const {
  // Proposal q(theta) ~ theta exp(-theta^2/(4B)) on [0, pi], inverted exactly;
  // accepting with probability sin(theta)/theta <= 1 gives the target exactly.
  for (;;) {
    const double u = s.next();
    const double theta = std::sqrt(-4.0 * B_ * std::log1p(-u * cdf_scale_));
    const double accept = theta > 1e-4 ? std::sin(theta) / theta : 1.0 - theta * theta / 6.0;
    if (s.next() < accept) return std::min(theta, kPi);
  }
}

}  // namespace bs
