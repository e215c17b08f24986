#include "gaussian_lobe.h"
#include "phase.h"

namespace bs {
namespace {

// The paper's Gaussian phase function (Eq. 12) on the sphere.
class GaussianPhase final : public PhaseFunction {
 public:
  explicit GaussianPhase(double B) : lobe_(B) {}
  double eval_theta(double theta) const override { return lobe_.eval_theta(theta); }
  double eval(const Vec3& wi, const Vec3& wo) const override { return lobe_.eval_between(wi, wo); }
  double sample_theta(Sampler& s) const override { return lobe_.sample_theta(s); }
  double mean_cosine() const override { return lobe_.mean_cosine(); }
  double mean_theta2() const override { return lobe_.mean_theta2(); }
  double equivalent_B() const override { return lobe_.B(); }
  std::string name() const override { return "gaussian"; }

 private:
  GaussianLobe lobe_;
};

}  // namespace

std::unique_ptr<PhaseFunction> make_gaussian_phase(double B) { return std::make_unique<GaussianPhase>(B); }

}  // namespace bs
