#include "core/physics/phase.h"

namespace bs {

PhaseSample PhaseFunction::sample(const Vec3& wi, Sampler& s) const {
  const double theta = sample_theta(s);
  const double phi = 2.0 * kPi * s.next();
  PhaseSample r;
  r.wo = normalize(spherical_direction(Frame(wi), std::cos(theta), std::sin(theta), phi));
  r.value = r.pdf = eval_theta(theta);
  return r;
}

}  // namespace bs
