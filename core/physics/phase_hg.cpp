#include <fmt/format.h>

#include "core/util/error.h"
#include "core/physics/phase.h"
#include "core/util/quadrature.h"

namespace bs {
namespace {

// p(theta) = (1 - g^2) / (4 pi (1 + g^2 - 2 g cos theta)^1.5), g > 0 forward.
class HenyeyGreenstein final : public PhaseFunction {
 public:
  explicit HenyeyGreenstein(double g) : g_(g) {
    if (!(std::abs(g) < 1.0))
      throw InputError(fmt::format("phase.g = {}: Henyey-Greenstein needs |g| < 1", g));
    theta2_ = integrate([&](double t) { return 2 * kPi * std::sin(t) * t * t * eval_theta(t); }, 0, kPi, 1e-12,
                        0, 20000).value;
  }
  double eval_theta(double theta) const override {
    // 1 - cos(theta) written as 2 sin^2(theta/2) keeps the peak accurate as g -> 1.
    const double s = std::sin(0.5 * theta);
    const double denom = (1 - g_) * (1 - g_) + 4.0 * g_ * s * s;
    return (1 - g_ * g_) / (4.0 * kPi * denom * std::sqrt(denom));
  }
  double eval(const Vec3& wi, const Vec3& wo) const override {
    // The same with 4 sin^2(theta/2) = |wi - wo|^2: no angle, no trigonometry.
    const Vec3 dm = wi - wo;
    const double denom = (1 - g_) * (1 - g_) + g_ * dot(dm, dm);
    return (1 - g_ * g_) / (4.0 * kPi * denom * std::sqrt(denom));
  }
  double sample_theta(Sampler& s) const override {
    const double u = s.next();
    double cos_t;
    if (std::abs(g_) < 1e-4) {
      // The map below multiplied out: no division by g, so it stays exact as
      // g -> 0 (isotropic sampling here would be off by ~3g in density) and
      // keeps its orientation (u = 1 forward).
      const double d = 1 - g_ + 2 * g_ * u, q = 1 + g_ * g_;
      cos_t = (2 * u * (1 - g_) * q + 2 * g_ * u * u * q - (1 - g_) * (1 - g_)) / (d * d);
    } else {
      const double sq = (1 - g_ * g_) / (1 - g_ + 2 * g_ * u);
      cos_t = (1 + g_ * g_ - sq * sq) / (2 * g_);
    }
    return std::acos(std::clamp(cos_t, -1.0, 1.0));
  }
  double mean_cosine() const override { return g_; }
  double mean_theta2() const override { return theta2_; }
  double equivalent_B() const override { return 0.5 * (1.0 - g_); }
  std::string name() const override { return "henyey_greenstein"; }

 private:
  double g_, theta2_;
};

}  // namespace

std::unique_ptr<PhaseFunction> make_henyey_greenstein_phase(double g) {
  return std::make_unique<HenyeyGreenstein>(g);
}

}  // namespace bs
