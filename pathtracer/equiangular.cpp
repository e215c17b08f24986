#include "pathtracer/distance_samplers.h"

namespace bs::pt {

Equiangular::Equiangular(const Ray& r, double t0, double t1, const Vec3& p) : t0_(t0), t1_(t1) {
  if (!(t1 > t0)) return;
  delta_ = dot(p - r.o, r.d);
  const Vec3 foot = r.at(delta_) - p;
  h_ = length(foot);
  // A light (almost) on the ray's line: the density degenerates to a delta at
  // the light; this strategy then abstains (the others cover the segment).
  if (!(h_ > 1e-9 * std::max(1.0, std::abs(delta_))) || !std::isfinite(h_)) return;
  e_h_ = foot / h_;
  theta_a_ = std::atan2(t0 - delta_, h_);
  theta_b_ = std::isfinite(t1) ? std::atan2(t1 - delta_, h_) : 0.5 * kPi;
  valid_ = theta_b_ > theta_a_;
}

double Equiangular::sample(double u) const {
  const double theta = (1.0 - u) * theta_a_ + u * theta_b_;
  return std::clamp(delta_ + h_ * std::tan(theta), t0_, t1_);
}

double Equiangular::pdf(double t) const {
  if (!valid_ || t < t0_ || t > t1_) return 0.0;
  const double x = t - delta_;
  return h_ / ((theta_b_ - theta_a_) * (h_ * h_ + x * x));
}

}  // namespace bs::pt
