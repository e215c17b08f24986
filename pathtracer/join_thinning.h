#pragma once
// Russian roulette on the connections of bidir_connect.cpp (joins) and
// integrator.cpp (a medium vertex's next-event estimation). A connection
// carries the product of two phase values, one at each end; in a forward
// scatterer most pairs of vertices are far from facing each other and that
// product is orders of magnitude below its peak, while the connection still
// pays for the phase values (acos, exp), the transmittance and the MIS
// weight. Such a connection is kept with probability
//   q = min(1, ph(c_1) ph(c_2) / (eps ph_max^2))
// and weighed by 1/q, which is unbiased for any q > 0 (path_mis.h's weights
// do not see q; they only need to sum to one). ph is the phase function
// tabulated over x = 1 - cos(theta) in bins of 1/32 octave (from the float's
// bits: no square root or logarithm), each bin holding the function's
// maximum over it; c_1, c_2 the cosines of the two scattering angles; eps =
// options.h join_thinning.
//
// Joins (bidir_connect.cpp) also carry T(t) / t^2 between their vertices, t
// their distance: with options.h join_range = R > 0 a join is kept with
//   q = min(1, ph(c_1) ph(c_2) / (eps ph_max^2)) g(t),
//   g(t) = min(1, (t_R / t)^2 exp(-sigma (t - t_R))),  t_R = R / sigma_t,
// sigma = sigma_t rho0 for a homogeneous medium (T = exp(-sigma t) exactly)
// and 0 otherwise (T <= 1): a join is thinned further only where its bound
// is below that of a join at t_R, and g <= 1 so q never exceeds the
// phase-only q. The camera and light throughputs are left out: the walks'
// own roulettes keep them near one.
//
// Groups (bidir_connect.cpp): a sphere holding a few vertices of a subpath
// bounds their q by Q, from the least scattering angle at x toward the
// sphere (the phase's tail maximum there) and the least distance. One
// uniform u_g drops the whole group when u_g >= Q; otherwise each vertex is
// kept with probability q / Q, so that it is kept with probability q, as
// without the groups. Most groups of a forward scatterer's subpaths lie
// outside the narrow cone where q is not tiny: the scan pays one test for them.
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/physics/phase.h"

namespace bs::pt {

class JoinThinning {
 public:
  JoinThinning(const PhaseFunction& ph, double eps) : eps_(eps) {
    if (!(eps > 0)) return;
    const int n = bin(2.0f) + 1;
    tab_.assign(n, 0.0);
    double peak = 0;
    for (int k = 0; k < n; ++k) {
      // Bin k covers x in [lo, hi): the maximum over a few points of it (the
      // exact maximum for the monotone lobes, at lo).
      const double lo = k == 0 ? 0.0 : x_of(k), hi = std::min(2.0, x_of(k + 1));
      double m = 0;
      for (int s = 0; s <= 4; ++s) m = std::max(m, ph.eval_theta(std::acos(std::clamp(1 - (lo + (hi - lo) * s / 4), -1.0, 1.0))));
      tab_[k] = m;
      peak = std::max(peak, m);
    }
    peak_ = peak;
    inv_ = 1 / (eps_ * peak * peak);
    // tail_[k]: the largest bin value at or beyond bin k (= tab_ for a monotone lobe).
    tail_ = tab_;
    for (int k = n - 2; k >= 0; --k) tail_[k] = std::max(tail_[k], tail_[k + 1]);
  }
  // The join distance factor g(t) (above): reference distance t_R (length)
  // and the medium's extinction sigma (1/length; 0 where not homogeneous).
  void set_range(double t_R, double sigma) {
    range_ = eps_ > 0 && t_R > 0;
    tr2_ = static_cast<float>(t_R * t_R);
    tr_ = static_cast<float>(t_R);
    sigma_ = static_cast<float>(sigma);
  }
  bool on() const { return eps_ > 0; }
  bool range_on() const { return range_; }
  // The table's bound of the phase value at cosine c (join_resample.h's scores).
  double bound(float c) const { return at(c); }
  // A bound Q >= q (of the range roulette when range_on()) over every join
  // from x (cx) with the camera side's unit direction cw to a point of the
  // sphere g = (centre, radius); Q >= 1 where no bound below 1 holds. The
  // float arithmetic is given margins toward larger Q: the bound only needs
  // to hold, not to be tight.
  // The sphere must hold the points with a relative margin of about 1e-5 of
  // its radius (join_pool.cpp's spheres do), and the margins here are taken
  // relative to the distance d from x to the centre, so that rounding in d,
  // sin and cos cannot make Q fall below a q it bounds.
  double group_bound(const float* cx, const float* cw, const float* g) const {
    const float vx = g[0] - cx[0], vy = g[1] - cx[1], vz = g[2] - cx[2], r = g[3];
    const float d2 = vx * vx + vy * vy + vz * vz;
    if (!(d2 > r * r * 1.0001f)) return 2.0;  // x in (or at) the sphere: every direction
    const float d = std::sqrt(d2), sa = std::min(1.0f, r * (1 + 1e-5f) / d), ca = std::sqrt(std::max(0.0f, 1 - sa * sa));
    const float ct = (vx * cw[0] + vy * cw[1] + vz * cw[2]) / d;
    // The sine from the cross product: sqrt(1 - ct^2) loses it where ct is near -1.
    const float ex = vy * cw[2] - vz * cw[1], ey = vz * cw[0] - vx * cw[2], ez = vx * cw[1] - vy * cw[0];
    const float st = std::min(1.0f, std::sqrt(ex * ex + ey * ey + ez * ez) / d);
    // The cosine of the least angle between cw and a direction into the sphere.
    const float c_min = ct >= ca ? 1.0f : ct * ca + st * sa;
    double Q = tail_[std::min(bin(1.0f - std::min(1.0f, c_min + 1e-5f)), static_cast<int>(tail_.size()) - 1)] * inv_ * peak_;
    if (range_) {
      const float t = std::max(0.0f, d * (1 - 1e-5f) - r * (1 + 1e-5f));
      if (t > tr_) Q *= std::min(1.0, 1.0001 * tr2_ / (t * t) * std::exp(-sigma_ * (t - tr_)));
    }
    return Q;
  }
  // The cosines and distance of the join from x (cx) with the camera side's
  // unit direction cw to a vertex stored as 6 floats h (its y and din, as in
  // join_pool.h's hot copy), computed as the scan of bidir_connect.cpp does.
  struct Geometry {
    float c1, c2, t, t2;
  };
  static Geometry geometry(const float* cx, const float* cw, const float* h) {
    const float dx = h[0] - cx[0], dy = h[1] - cx[1], dz = h[2] - cx[2];
    Geometry g;
    g.t2 = dx * dx + dy * dy + dz * dz;
    const float inv = g.t2 > 0 ? 1 / std::sqrt(g.t2) : 0.0f;  // 0: no roulette (c = 0 is kept or not alike)
    g.c1 = (dx * cw[0] + dy * cw[1] + dz * cw[2]) * inv;
    g.c2 = -(dx * h[3] + dy * h[4] + dz * h[5]) * inv;
    g.t = g.t2 * inv;
    return g;
  }
  // The roulette of a join of that geometry (with the distance factor when range_on()).
  double roulette(const Geometry& g, double u) const {
    return range_ ? roulette(g.c1, g.c2, g.t, g.t2, u) : roulette(g.c1, g.c2, u);
  }
  // The probability of keeping a connection whose scattering angles have cosines c1, c2.
  double keep(double c1, double c2) const { return std::min(1.0, at(c1) * at(c2) * inv_); }
  // The roulette with uniform u in [0, 1): 0 = drop, else the weight 1/q (>= 1).
  // Looks at c2 only when c1 leaves a chance.
  double roulette(float c1, float c2, double u) const {
    const double a = at(c1) * inv_;
    if (u >= a * peak_) return 0.0;
    const double q = a * at(c2);
    if (q >= 1) return 1.0;
    return u < q ? 1 / q : 0.0;
  }
  // The same with the distance factor g(t) of a join whose vertices are t
  // apart (t2 = t^2, both from floats: the decision only, the weight is 1/q).
  double roulette(float c1, float c2, float t, float t2, double u) const {
    const double a = at(c1) * inv_;
    if (u >= a * peak_) return 0.0;
    double q = a * at(c2);
    if (range_ && t > tr_) q *= std::min(1.0f, tr2_ / t2 * std::exp(-sigma_ * (t - tr_)));
    if (q >= 1) return 1.0;
    return u < q ? 1 / q : 0.0;
  }

 private:
  static constexpr float kMinX = 1e-9f;  // below: the first bin
  static int bin(float x) {
    if (!(x > kMinX)) return 0;
    return static_cast<int>((std::bit_cast<uint32_t>(x) >> 18) - (std::bit_cast<uint32_t>(kMinX) >> 18)) + 1;
  }
  static double x_of(int k) {  // the lower edge of bin k >= 1
    return std::bit_cast<float>(((std::bit_cast<uint32_t>(kMinX) >> 18) + static_cast<uint32_t>(k - 1)) << 18);
  }
  double at(float c) const { return tab_[std::min(bin(1.0f - c), static_cast<int>(tab_.size()) - 1)]; }
  double eps_, inv_ = 0, peak_ = 0;
  bool range_ = false;
  float tr_ = 0, tr2_ = 0, sigma_ = 0;  // t_R (length), t_R^2, sigma (1/length)
  std::vector<double> tab_, tail_;
};

}  // namespace bs::pt
