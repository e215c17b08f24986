#pragma once
// The spherical Gaussian lobe shared by the Gaussian phase function and the
// beam's angular profile (docs/paper-notes.md, "Phase function and beam on the sphere"):
//   f(theta) = exp(-theta^2 / (4 B)) / N(B),  theta in [0, pi],
//   N(B) = 2 pi int_0^pi exp(-theta^2/(4B)) sin(theta) dtheta,
// a density over solid angle (1/sr) about a unit axis. For small B it is the
// paper's planar Eq. 12 with per-axis variance 2B and <theta^2> = 4B.
// Valid for 1e-12 <= B <= 1e3; sampling is exact (no tables).
#include "core/util/math.h"
#include "core/util/rng.h"

namespace bs {

class GaussianLobe {
 public:
  explicit GaussianLobe(double B);  // throws InputError outside the valid range
  double B() const { return B_; }
  double eval_theta(double theta) const { return std::exp(-theta * theta / (4.0 * B_)) / norm_; }
  // f at the angle between unit vectors a and b (angle_between_sq: no atan2).
  double eval_between(const Vec3& a, const Vec3& b) const {
    return std::exp(-angle_between_sq(a, b) * inv_4B_) * inv_norm_;  // no division on the path
  }
  // Draws theta with density 2 pi sin(theta) f(theta) on [0, pi].
  double sample_theta(Sampler& s) const;
  double normalization() const { return norm_; }  // N(B), sr
  double mean_cosine() const { return mean_cos_; }
  double mean_theta2() const { return mean_theta2_; }  // <theta^2>, rad^2

 private:
  double B_, norm_, mean_cos_, mean_theta2_;
  double inv_4B_, inv_norm_;  // 1/(4B) (1/rad^2), 1/N(B) (1/sr)
  double cdf_scale_;  // 1 - exp(-pi^2/(4B)): mass of the theta exp(..) proposal on [0, pi]
};

}  // namespace bs
