#include "pathtracer/gaussian_phase_fast.h"

namespace bs::pt {
namespace {

// Everything but eval() is the lobe's own (core/phase_gaussian.cpp).
class FastGaussianPhase final : public PhaseFunction {
 public:
  explicit FastGaussianPhase(double B) : lobe_(B), inv_4B_(1.0 / (4.0 * B)), inv_norm_(1.0 / lobe_.normalization()) {}
  double eval_theta(double theta) const override { return lobe_.eval_theta(theta); }
  double eval(const Vec3& wi, const Vec3& wo) const override {
    return std::exp(-theta_sq_between(wi, wo) * inv_4B_) * inv_norm_;
  }
  double sample_theta(Sampler& s) const override { return lobe_.sample_theta(s); }
  double mean_cosine() const override { return lobe_.mean_cosine(); }
  double mean_theta2() const override { return lobe_.mean_theta2(); }
  double equivalent_B() const override { return lobe_.B(); }
  std::string name() const override { return "gaussian"; }

 private:
  GaussianLobe lobe_;
  double inv_4B_, inv_norm_;  // 1/(4B) (1/rad^2), 1/N(B) (1/sr)
};

}  // namespace

std::unique_ptr<PhaseFunction> make_fast_phase(const PhaseFunction& scene_phase) {
  if (scene_phase.name() != "gaussian") return nullptr;
  return std::make_unique<FastGaussianPhase>(scene_phase.equivalent_B());
}

}  // namespace bs::pt
