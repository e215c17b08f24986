#pragma once
// Samplers of a distance t along one ray segment [t0, t1] (length units).
// Each has sample(u) -> t and pdf(t) (1/length), the density of sample() over
// t; pdf is 0 outside [t0, t1] and 0 everywhere when !valid(). They are the
// strategies combined by multiple importance sampling in integrator.cpp:
//  - FreeFlight:   the medium's own free-flight density sigma_t rho(t) T(0, t)
//                  (it does not integrate to 1: the rest is the escape/hit
//                  probability T(0, t_end)). Used to continue paths.
//  - Equiangular:  Kulla & Fajardo 2012, density ~ 1 / (h^2 + (t - Delta)^2)
//                  about a point light (docs/paper-notes.md, "Exact references"),
//                  uniform in the angle of the frame core/physics/equiangular.h.
//  - BeamProfile:  equiangular change of variable t <-> theta (the angle at
//                  the light), then theta drawn from a truncated Gaussian
//                  matching the beam's angular profile exp(-theta_l^2/(4 B_l))
//                  as seen along the ray. In theta the integrand of single
//                  scattering is the beam profile times slowly varying
//                  factors, so the relative noise does not grow as B_l -> 0.
#include "core/physics/beam.h"
#include "core/physics/equiangular.h"
#include "core/util/math.h"
#include "core/physics/medium.h"
#include "pathtracer/truncated_normal.h"

namespace bs::pt {

class FreeFlight {
 public:
  FreeFlight(const Medium& m, const Ray& r) : m_(&m), r_(r) {}
  double sample(double u) const { return m_->sample_free_flight(r_, u); }  // +inf: escapes
  // Density at t given the transmittance T(0, t) the caller already has.
  double pdf(double t, double transmittance) const { return m_->sigma_t * m_->rho(r_.at(t)) * transmittance; }
  double pdf(double t) const { return pdf(t, m_->transmittance(r_, 0, t)); }

 private:
  const Medium* m_;
  Ray r_;
};

// The part the segment samplers share: whether the segment has any mass for
// them (sample() and pdf() as above; pdf is 0 everywhere when not valid).
class SegmentSampler {
 public:
  bool valid() const { return valid_; }

 protected:
  bool valid_ = false;
};

class Equiangular : public SegmentSampler {
 public:
  // Segment [t0, t1] of ray r (t1 may be +inf); light at point p.
  Equiangular(const Ray& r, double t0, double t1, const Vec3& p);
  double sample(double u) const;
  double pdf(double t) const;
  // Angle of the ray point t seen from the light, measured from the foot point.
  double theta_of(double t) const { return f_.theta(t); }
  double delta() const { return f_.delta; }  // ray parameter of the foot point
  double h() const { return f_.h; }          // light's distance from the ray's line
  double theta_a() const { return theta_a_; }
  double theta_b() const { return theta_b_; }
  const Vec3& foot_dir() const { return e_h_; }  // unit, light -> foot point

 private:
  EquiangularFrame f_;
  double t0_, t1_, theta_a_ = 0, theta_b_ = 0;
  Vec3 e_h_;
};

class BeamProfile : public SegmentSampler {
 public:
  // Needs a beam with B_l > 0 (a pencil beam has no profile to sample).
  BeamProfile(const Ray& r, double t0, double t1, const BeamLight& beam);
  double sample(double u) const;
  double pdf(double t) const;

 private:
  Equiangular eq_;
  TruncatedNormal theta_;
};

}  // namespace bs::pt
