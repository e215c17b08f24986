#include "core/physics/beam.h"

#include <fmt/format.h>

#include "core/util/error.h"

namespace bs {

BeamLight::BeamLight(const Vec3& position, const Vec3& direction, double B_l, double power)
    : position_(position), B_l_(B_l), power_(power) {
  const double len = length(direction);
  if (!(len > 0) || !std::isfinite(len)) throw InputError("beam direction must be a non-zero finite vector");
  frame_ = Frame(direction / len);
  if (!(B_l >= 0)) throw InputError(fmt::format("beam B_l = {} must be >= 0", B_l));
  if (!(power >= 0) || !std::isfinite(power)) throw InputError(fmt::format("beam power = {} must be >= 0", power));
  if (B_l > 0) lobe_.emplace(B_l);
}

double BeamLight::intensity(const Vec3& w) const {
  return lobe_ ? power_ * lobe_->eval_between(w, frame_.w) : 0.0;
}

EmissionSample BeamLight::sample_emission(Sampler& s) const {
  EmissionSample e;
  if (!lobe_) {
    e.w = frame_.w;
    e.pdf = 0.0;
    e.weight = power_;
    return e;
  }
  const double theta = lobe_->sample_theta(s);
  const double phi = 2.0 * kPi * s.next();
  e.w = normalize(spherical_direction(frame_, std::cos(theta), std::sin(theta), phi));
  e.pdf = lobe_->eval_theta(theta);
  e.weight = power_;
  return e;
}

}  // namespace bs
