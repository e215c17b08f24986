#pragma once
// Phase function contract.
//
// Direction convention: both arguments are directions of PROPAGATION. wi is
// the direction the light travels before the scattering event, wo after it.
// Forward scattering is wo == wi, the scattering angle is theta = angle(wi, wo),
// and Henyey-Greenstein with g > 0 peaks at cos(theta) = dot(wi, wo) = 1.
// (A path traced from the eye travels against the light: for a camera ray of
// direction d the light leaves the scattering point along wo = -d.)
// Values are densities over solid angle (1/sr) normalised over the sphere.
#include <memory>
#include <string>

#include "core/physics/gaussian_lobe.h"
#include "core/util/math.h"
#include "core/util/rng.h"

namespace bs {

struct PhaseSample {
  Vec3 wo;           // sampled outgoing propagation direction, unit
  double value = 0;  // eval(wi, wo), 1/sr
  double pdf = 0;    // solid-angle pdf of wo, 1/sr (== value: all samplers are exact)
};

class PhaseFunction {
 public:
  virtual ~PhaseFunction() = default;
  virtual double eval_theta(double theta) const = 0;  // p as a function of scattering angle, 1/sr
  // p from the two directions; phase functions override it where the angle
  // itself (an atan2) is not needed.
  virtual double eval(const Vec3& wi, const Vec3& wo) const { return eval_theta(angle_between(wi, wo)); }
  double pdf(const Vec3& wi, const Vec3& wo) const { return eval(wi, wo); }
  virtual double sample_theta(Sampler& s) const = 0;  // density 2 pi sin(theta) p(theta)
  PhaseSample sample(const Vec3& wi, Sampler& s) const;
  virtual double mean_cosine() const = 0;  // g = <cos theta>
  virtual double mean_theta2() const = 0;  // <theta^2>, rad^2 (Eq. 11 on the sphere)
  // The paper's width parameter: B such that <theta^2> = 4B in the small-angle
  // limit. Exact for the Gaussian; for others the small-angle equivalent
  // (1 - g)/2, since 1 - <cos> ~ <theta^2>/2.
  virtual double equivalent_B() const = 0;
  virtual std::string name() const = 0;
};

// The paper's Gaussian phase function (Eq. 12) on the sphere. Open for
// variants that evaluate the same lobe another way and override eval alone
// (pathtracer/gaussian_phase_fast.cpp).
class GaussianPhase : public PhaseFunction {
 public:
  explicit GaussianPhase(double B) : lobe_(B) {}
  double eval_theta(double theta) const override { return lobe_.eval_theta(theta); }
  double eval(const Vec3& wi, const Vec3& wo) const override { return lobe_.eval_between(wi, wo); }
  double sample_theta(Sampler& s) const override { return lobe_.sample_theta(s); }
  double mean_cosine() const override { return lobe_.mean_cosine(); }
  double mean_theta2() const override { return lobe_.mean_theta2(); }
  double equivalent_B() const override { return lobe_.B(); }
  std::string name() const override { return "gaussian"; }

 protected:
  const GaussianLobe& lobe() const { return lobe_; }

 private:
  GaussianLobe lobe_;
};

std::unique_ptr<PhaseFunction> make_isotropic_phase();
std::unique_ptr<PhaseFunction> make_henyey_greenstein_phase(double g);  // |g| < 1
std::unique_ptr<PhaseFunction> make_gaussian_phase(double B);           // 1e-12 <= B <= 1e3

}  // namespace bs
