#include "core/physics/phase.h"

namespace bs {
namespace {

class Isotropic final : public PhaseFunction {
 public:
  double eval_theta(double) const override { return 1.0 / (4.0 * kPi); }
  double eval(const Vec3&, const Vec3&) const override { return 1.0 / (4.0 * kPi); }
  double sample_theta(Sampler& s) const override { return std::acos(std::clamp(1.0 - 2.0 * s.next(), -1.0, 1.0)); }
  double mean_cosine() const override { return 0.0; }
  double mean_theta2() const override { return kPi * kPi / 2.0 - 2.0; }
  double equivalent_B() const override { return 0.5; }
  std::string name() const override { return "isotropic"; }
};

}  // namespace

std::unique_ptr<PhaseFunction> make_isotropic_phase() { return std::make_unique<Isotropic>(); }

}  // namespace bs
