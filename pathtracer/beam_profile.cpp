#include "pathtracer/distance_samplers.h"

namespace bs::pt {

namespace {
// The Gaussian in theta (the equiangular angle) that matches the beam seen
// along the ray. With e_h the direction light -> foot point and d the ray
// direction, the direction light -> ray point is cos(theta) e_h + sin(theta) d,
// and its cosine with the beam axis a is c cos(theta - theta0), where
// c = |in-plane part of a| = cos(theta_min) and theta0 = atan2(a.d, a.e_h).
// For small angles the beam angle is theta_l^2 ~ theta_min^2 + (theta - theta0)^2,
// so exp(-theta_l^2/(4 B_l)) is a Gaussian in theta of variance 2 B_l.
TruncatedNormal make_theta(const Equiangular& eq, const Ray& r, const BeamLight& beam) {
  if (!eq.valid() || beam.is_delta()) return TruncatedNormal(0, 0, 0, 0);
  const Vec3& a = beam.direction();
  const double theta0 = std::atan2(dot(a, r.d), dot(a, eq.foot_dir()));
  return TruncatedNormal(theta0, beam.sigma_angle(), eq.theta_a(), eq.theta_b());
}
}  // namespace

BeamProfile::BeamProfile(const Ray& r, double t0, double t1, const BeamLight& beam)
    : eq_(r, t0, t1, beam.position()), theta_(make_theta(eq_, r, beam)) {
  valid_ = eq_.valid() && theta_.valid();
}

double BeamProfile::sample(double u) const {
  const double theta = theta_.sample(u);
  return eq_.delta() + eq_.h() * std::tan(theta);
}

double BeamProfile::pdf(double t) const {
  if (!valid_) return 0.0;
  const double theta = eq_.theta_of(t);
  // dtheta/dt = h / (h^2 + (t - Delta)^2)
  const double x = t - eq_.delta();
  return theta_.pdf(theta) * eq_.h() / (eq_.h() * eq_.h() + x * x);
}

}  // namespace bs::pt
