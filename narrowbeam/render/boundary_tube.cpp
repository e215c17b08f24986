#include "render/boundary_tube.h"

#include <algorithm>

#include "render/quadratic.h"
#include "render/render_setup.h"

namespace bs::nb {

BoundaryTube::BoundaryTube(const BeamLight& beam, const BeamParams& params, const Medium& medium, double psi_th, int knots)
    : beam_(beam) {
  const size_t n = params.z.size();
  L_ = params.length();
  std::vector<double> fine(n, 0.0);
  const GaussianLobe* lobe = beam.lobe();
  for (size_t i = 0; i < n; ++i) {
    double r = params.r_th.empty() ? 0.0 : params.r_th[i];
    const double z = params.z[i];
    if (lobe && z > 0) {
      const double arg = std::exp(-medium.sigma_t * params.zeta[i]) / (lobe->normalization() * psi_th * z * z);
      if (arg > 1) {
        const double theta = std::min(beam.cone_angle(std::log(arg)), 89.0 * kPi / 180.0);
        r = std::max(r, z * std::tan(theta));
      }
    }
    fine[i] = r;
  }
  if (lobe) ball_ = std::sqrt(lobe->eval_theta(0.5 * kPi) / psi_th);
  const int K = std::max(1, std::min<int>(knots, static_cast<int>(n) - 1));
  dz_ = L_ / K;
  inv_knot_dz_ = dz_ > 0 ? 1.0 / dz_ : 0.0;
  R_.assign(K + 1, 0.0);
  const auto idx = [&](int k) { return static_cast<size_t>(std::llround(static_cast<double>(k) * (n - 1) / K)); };
  for (int k = 0; k <= K; ++k) {
    const size_t lo = idx(std::max(k - 1, 0)), hi = idx(std::min(k + 1, K));
    for (size_t i = lo; i <= hi && i < n; ++i) R_[k] = std::max(R_[k], fine[i]);
  }
  R_max_ = *std::max_element(R_.begin(), R_.end());
}

double BoundaryTube::radius(double z) const {
  if (!(z >= 0) || z > L_ || R_.size() < 2) return 0.0;
  const double u = z / dz_;
  const size_t k = std::min(static_cast<size_t>(u), R_.size() - 2);
  const double f = u - k;
  return R_[k] * (1 - f) + R_[k + 1] * f;
}

bool BoundaryTube::hull(const Ray& ray, double t_end, double* t0, double* t1) const {
  const Frame& fr = beam_.frame();
  return hull_local(fr.to_local(ray.o - beam_.position()), fr.to_local(ray.d), t_end, t0, t1);
}

bool BoundaryTube::hull_local(const Vec3& o, const Vec3& d, double t_end, double* t0, double* t1) const {
  double lo = kInf, hi = -kInf;
  double b0, b1;
  if (ball_ > 0 && clip_to_ball(Ray{o, d}, Vec3{}, ball_, t_end, &b0, &b1)) {
    lo = b0;
    hi = b1;
  }
  LocalRay r;
  if (cull(o, d, t_end, &r)) widen_by_segments(r, &lo, &hi);
  if (!(hi > lo)) return false;
  *t0 = std::max(lo, 0.0);
  *t1 = std::min(hi, t_end);
  return *t1 > *t0;
}

bool BoundaryTube::cull(const Vec3& o, const Vec3& d, double t_end, LocalRay* r) const {
  r->o = o;
  r->d = d;
  r->dperp2 = d.x * d.x + d.y * d.y;
  r->odp = o.x * d.x + o.y * d.y;
  r->operp2 = o.x * o.x + o.y * o.y;
  // The ray is within R_max of the axis only on [ta, tb].
  r->ta = 0;
  r->tb = t_end;
  if (r->dperp2 > 0) {
    double r0, r1;
    if (solve_quadratic(r->dperp2, 2 * r->odp, r->operp2 - R_max_ * R_max_, &r0, &r1) < 2) return false;
    r->ta = std::max(r->ta, r0);
    r->tb = std::min(r->tb, r1);
  } else if (r->operp2 > R_max_ * R_max_) {
    return false;
  }
  if (!(r->tb > r->ta)) return false;
  r->inv_dz = std::abs(d.z) > 1e-15 ? 1.0 / d.z : 0.0;
  r->t_min = r->dperp2 > 0 ? -r->odp / r->dperp2 : 0.0;
  return true;
}

// Segment k's part of the ray inside the tube; false if none.
bool BoundaryTube::segment(const LocalRay& r, int k, double* in_lo, double* in_hi) const {
  const Vec3& o = r.o;
  const Vec3& d = r.d;
  const double z0 = k * dz_, z1 = (k + 1) * dz_;
  // Ray parameters where z(t) is inside [z0, z1].
  double s0 = r.ta, s1 = r.tb;
  if (std::abs(d.z) > 1e-15) {
    double u0 = (z0 - o.z) * r.inv_dz, u1 = (z1 - o.z) * r.inv_dz;
    if (u0 > u1) std::swap(u0, u1);
    s0 = std::max(s0, u0);
    s1 = std::min(s1, u1);
  } else if (o.z < z0 || o.z > z1) {
    return false;
  }
  if (!(s1 > s0)) return false;
  // Cheap reject: the ray stays farther from the axis than the segment's larger radius.
  const double tm = std::clamp(r.t_min, s0, s1), Rk = std::max(R_[k], R_[k + 1]);
  if ((r.dperp2 * tm + 2 * r.odp) * tm + r.operp2 > Rk * Rk) return false;
  // Inside the frustum: r^2(t) <= (a + b z(t))^2.
  const double bs = (R_[k + 1] - R_[k]) * inv_knot_dz_, as = R_[k] - bs * z0;
  const double c0 = as + bs * o.z, c1 = bs * d.z;  // a + b z(t) = c0 + c1 t
  const double A = r.dperp2 - c1 * c1, Bq = 2 * (r.odp - c0 * c1), C = r.operp2 - c0 * c0;
  return quadratic_nonpositive(A, Bq, C, s0, s1, in_lo, in_hi);
}

// Segment k's t-range along the ray (unclipped), in t order.
void BoundaryTube::segment_t(const LocalRay& r, int k, double* s_lo, double* s_hi) const {
  if (!(std::abs(r.d.z) > 1e-15)) {
    *s_lo = -kInf;
    *s_hi = kInf;
    return;
  }
  const double u0 = (k * dz_ - r.o.z) * r.inv_dz, u1 = ((k + 1) * dz_ - r.o.z) * r.inv_dz;
  *s_lo = std::min(u0, u1);
  *s_hi = std::max(u0, u1);
}

// Segments partition the ray by z, and z is monotone in t: the first
// segment (in t order) with a hit holds the entry, the last the exit.
// A segment that starts (in t) at or after the ball's entry lo cannot
// lower lo, one that ends at or before the ball's exit hi cannot raise
// hi: both searches stop there (the ball, when it holds the ray's part
// near the source, leaves the segment loop with nothing to do). The
// result is the same hull.
void BoundaryTube::widen_by_segments(const LocalRay& r, double* lo, double* hi) const {
  // Knot segments the culled part of the ray spans in z.
  const double za = r.o.z + r.d.z * r.ta, zb = r.o.z + r.d.z * r.tb;
  const int K = static_cast<int>(R_.size()) - 1;
  const int ka = std::clamp(static_cast<int>(std::floor(std::min(za, zb) / dz_)), 0, K - 1);
  const int kb = std::clamp(static_cast<int>(std::floor(std::max(za, zb) / dz_)), 0, K - 1);
  if (std::max(za, zb) < 0 || std::min(za, zb) > L_) return;
  const bool up = r.d.z >= 0;
  const int first = up ? ka : kb, last = up ? kb : ka, step = up ? 1 : -1;
  double in_lo, in_hi, s_lo, s_hi;
  int k_stop = first - step;  // the second search stops before it
  for (int k = first; k != last + step; k += step) {
    segment_t(r, k, &s_lo, &s_hi);
    if (std::max(s_lo, r.ta) >= *lo) {  // no entry before the ball's from here on
      k_stop = k - step;
      break;
    }
    if (segment(r, k, &in_lo, &in_hi)) {
      *lo = std::min(*lo, in_lo);
      *hi = std::max(*hi, in_hi);
      k_stop = k;
      break;
    }
    k_stop = k;
  }
  for (int k = last; k != k_stop; k -= step) {
    segment_t(r, k, &s_lo, &s_hi);
    if (std::min(s_hi, r.tb) <= *hi) break;  // no exit after the ball's from here on
    if (segment(r, k, &in_lo, &in_hi)) {
      *hi = std::max(*hi, in_hi);
      break;
    }
  }
}

}  // namespace bs::nb
