#include "pathtracer/gaussian_phase_fast.h"

namespace bs::pt {
namespace {

// Everything but eval() is core's GaussianPhase (core/physics/phase.h).
class FastGaussianPhase final : public GaussianPhase {
 public:
  explicit FastGaussianPhase(double B)
      : GaussianPhase(B), inv_4B_(1.0 / (4.0 * B)), inv_norm_(1.0 / lobe().normalization()) {}
  double eval(const Vec3& wi, const Vec3& wo) const override {
    return std::exp(-theta_sq_between(wi, wo) * inv_4B_) * inv_norm_;
  }

 private:
  double inv_4B_, inv_norm_;  // 1/(4B) (1/rad^2), 1/N(B) (1/sr)
};

}  // namespace

std::unique_ptr<PhaseFunction> make_fast_phase(const PhaseFunction& scene_phase) {
  if (scene_phase.name() != "gaussian") return nullptr;
  return std::make_unique<FastGaussianPhase>(scene_phase.equivalent_B());
}

}  // namespace bs::pt
