#pragma once
// Gaussian beam light (the paper's spot/beam source, section 3.1): a point
// source at `position` whose radiant intensity about the unit axis `direction` is
//   I(w) = power * exp(-theta^2 / (4 B_l)) / N(B_l)   [W/sr],  theta = angle(w, direction),
// normalised so that its integral over the sphere is `power`. B_l = 0 is a
// collimated pencil beam: all power leaves along `direction` (a delta in angle).
#include <optional>

#include "gaussian_lobe.h"
#include "math.h"
#include "rng.h"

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
