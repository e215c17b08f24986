#include "pathtracer/distance_samplers.h"

namespace bs::pt {

Equiangular::Equiangular(const Ray& r, double t0, double t1, const Vec3& p) : t0_(t0), t1_(t1) {
  if (!(t1 > t0)) return;
  f_ = EquiangularFrame::about(r, p);
  // A light (almost) on the ray's line: the density degenerates to a delta at
  // the light; this strategy then abstains (the others cover the segment).
  if (!(f_.h > 1e-9 * std::max(1.0, std::abs(f_.delta))) || !std::isfinite(f_.h)) return;
  e_h_ = f_.foot / f_.h;
  theta_a_ = f_.theta(t0);
  theta_b_ = std::isfinite(t1) ? f_.theta(t1) : 0.5 * kPi;
  valid_ = theta_b_ > theta_a_;
}

double Equiangular::sample(double u) const {
  const double theta = (1.0 - u) * theta_a_ + u * theta_b_;
  return std::clamp(f_.t_of(theta), t0_, t1_);
}

double Equiangular::pdf(double t) const {
  if (!valid_ || t < t0_ || t > t1_) return 0.0;
  const double x = t - f_.delta;
  return f_.h / ((theta_b_ - theta_a_) * (f_.h * f_.h + x * x));
}

}  // namespace bs::pt
