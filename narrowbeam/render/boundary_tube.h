#pragma once
// The boundary tube of one beam (paper Eq. 55 and Fig. 2b), intersected with
// view rays exactly. The tube is the region
//   { 0 <= z <= L, r <= R(z) }  union  { |x - x_l| <= R_ball },
// z, r the beam-frame depth and radius, R(z) piecewise linear over K knots,
// so each segment is a cone frustum and a ray meets it where a quadratic is <= 0.
// R is a conservative envelope: R_k = max of the fine radii (all axis samples)
// over the two segments next to knot k, so the linear R between two knots is
// >= every fine radius inside. The fine radius at z_i is
//   max(r_th(z_i), r_ri(z_i)),
// r_th from the theory (Psi(z, r) < Psi_th beyond it), r_ri the radius beyond
// which the direct fluence I(theta) e^{-tau(z)} / (z^2 / cos^2 theta) drops
// below Psi_th (per unit power; the single-scattering term lives there). The
// ball covers light the beam sends backwards/sideways: beyond
// R_ball = sqrt(I(pi/2)/Psi_th) the direct fluence of every direction with
// theta >= pi/2 is below Psi_th. Outside the tube, then, both fluences are
// below Psi_th: tube_cut_bound() turns that into a bound on what is dropped.
#include <vector>

#include "core/scene/scene.h"
#include "theory/beam_params.h"

namespace bs::nb {

class BoundaryTube {
 public:
  BoundaryTube(const BeamLight& beam, const BeamParams& params, const Medium& medium, double psi_th, int knots = 48);
  // Hull [t0, t1] (within [0, t_end]) of the ray's part inside the tube; false if none.
  // The hull, not the union: what the paper's min/max depth pass gives.
  bool hull(const Ray& ray, double t_end, double* t0, double* t1) const;
  // The same for the ray o + t d given in the beam frame (origin at the source).
  bool hull_local(const Vec3& o, const Vec3& d, double t_end, double* t0, double* t1) const;
  double radius(double z) const;  // R(z), length; 0 outside [0, L]
  double ball_radius() const { return ball_; }
  double length() const { return L_; }
  const std::vector<double>& knot_radii() const { return R_; }

 private:
  // A ray in the beam frame with what every segment test uses: r^2(t) =
  // dperp2 t^2 + 2 odp t + operp2, smallest at t_min; [ta, tb] the part
  // within R_max of the axis; inv_dz = 1 / d.z (0 for a ray across the axis).
  struct LocalRay {
    Vec3 o, d;
    double dperp2 = 0, odp = 0, operp2 = 0;
    double ta = 0, tb = 0;
    double inv_dz = 0, t_min = 0;
  };
  // hull_local's steps: the cull (false: never within R_max of the axis over
  // [0, t_end]), segment k's part inside the tube and its t-range, and the
  // two searches that widen [lo, hi] (the ball's part, or empty) to the hull.
  bool cull(const Vec3& o, const Vec3& d, double t_end, LocalRay* r) const;
  bool segment(const LocalRay& r, int k, double* in_lo, double* in_hi) const;
  void segment_t(const LocalRay& r, int k, double* s_lo, double* s_hi) const;
  void widen_by_segments(const LocalRay& r, double* lo, double* hi) const;
  const BeamLight& beam_;
  double L_ = 0, dz_ = 0, R_max_ = 0, ball_ = 0;
  double inv_knot_dz_ = 0;  // 1 / dz_
  std::vector<double> R_;  // K + 1 knot radii at z_k = k dz_
};

}  // namespace bs::nb
