#pragma once
// Gaussian beam light (the paper's spot/beam source, section 3.1): a point
// source at `position` whose radiant intensity about the unit axis `direction` is
//   I(w) = power * exp(-theta^2 / (4 B_l)) / N(B_l)   [W/sr],  theta = angle(w, direction),
// normalised so that its integral over the sphere is `power`. B_l = 0 is a
// collimated pencil beam: all power leaves along `direction` (a delta in angle).
#include <cmath>
#include <optional>

#include "core/physics/gaussian_lobe.h"
#include "core/util/math.h"
#include "core/util/rng.h"

namespace bs {

struct EmissionSample {
  Vec3 w;              // emitted propagation direction, unit
  double pdf = 0;      // solid-angle pdf, 1/sr; 0 marks the delta direction of a pencil beam
  double weight = 0;   // power-carrying weight I(w) / pdf = power (W), exact sampling
};

class BeamLight {
 public:
  BeamLight(const Vec3& position, const Vec3& direction, double B_l, double power);
  const Vec3& position() const { return position_; }  // length units
  const Vec3& direction() const { return frame_.w; }  // unit
  const Frame& frame() const { return frame_; }       // w = beam axis
  double B_l() const { return B_l_; }                 // angular width parameter, rad^2
  double power() const { return power_; }             // W
  // The beam's angular extent, both in rad from the axis, B_l = 0 giving 0.
  // cone_angle(c): the angle theta_c at which the intensity has fallen to
  // e^-c of its on-axis value, exp(-theta_c^2 / (4 B_l)) = e^-c, so
  // theta_c = sqrt(4 B_l c) (c >= 0, a natural log; not capped at pi: callers cap).
  double cone_angle(double c) const { return std::sqrt(4.0 * B_l_ * c); }
  // sigma_angle(): the lobe as a Gaussian in theta, exp(-theta^2 / (2 sigma^2)),
  // sigma = sqrt(2 B_l) (the rms angle per transverse axis in the small-angle limit).
  double sigma_angle() const { return std::sqrt(2.0 * B_l_); }
  bool is_delta() const { return !lobe_; }
  // Radiant intensity toward unit direction w, W/sr (0 for a pencil beam).
  double intensity(const Vec3& w) const;
  double intensity_theta(double theta) const { return lobe_ ? power_ * lobe_->eval_theta(theta) : 0.0; }
  EmissionSample sample_emission(Sampler& s) const;
  double pdf_emission(const Vec3& w) const { return lobe_ ? lobe_->eval_between(w, frame_.w) : 0.0; }
  const GaussianLobe* lobe() const { return lobe_ ? &*lobe_ : nullptr; }

 private:
  Vec3 position_;
  Frame frame_;
  double B_l_, power_;
  std::optional<GaussianLobe> lobe_;
};

}  // namespace bs
