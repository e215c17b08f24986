#include "cyl_tally.h"

#include <algorithm>
#include <cmath>

namespace bs::pc {

CylGrid::CylGrid(const PsiGrid& g)
    : nz(g.nz), nr(g.nr), dz(g.dz()), dr(g.dr()), z_max(g.z_max), r_max(g.r_max), r_max2(g.r_max * g.r_max) {}

namespace {

// Transverse geometry of a piece: a = (p.x, p.y), b = (d.x, d.y).
struct Transverse {
  double a2, ab, b2, cr2;  // |a|^2, a.b, |b|^2, (a x b)^2 = b2 * (closest approach)^2
  // First t where |a + b t| = R, going outward (the larger root).
  double exit_time(double R2) const {
    const double q = std::sqrt(std::max(0.0, b2 * R2 - cr2));
    return ab <= 0 ? (q - ab) / b2 : (R2 - a2) / (ab + q);
  }
  // First t where |a + b t| = R, coming inward (the smaller root; needs a2 >= R2, ab < 0).
  double entry_time(double R2) const {
    const double q = std::sqrt(std::max(0.0, b2 * R2 - cr2));
    return (a2 - R2) / (q - ab);
  }
};

inline int z_bin(const CylGrid& g, double z) {
  return std::clamp(static_cast<int>(std::floor(z / g.dz)), 0, g.nz - 1);
}
inline int r_bin(const CylGrid& g, double r2) {
  return std::min(static_cast<int>(std::sqrt(r2) / g.dr), g.nr - 1);
}

// Walks t in [ta, tb] on which r is monotone: Dir = -1 falling, +1 rising
// (0: constant r, the piece is parallel to the axis). r2a = r^2 at ta.
template <int Dir>
void walk(const CylGrid& g, const Vec3& p, const Vec3& d, const Transverse& tr, double ta, double tb, double r2a,
          double w, double* bins) {
  int i = z_bin(g, p.z + d.z * ta);
  int j = r_bin(g, r2a);
  // z planes: the next one ahead has index iz; z_left more crossings stay inside.
  const int di = d.z > 0 ? 1 : -1;
  const double inv_dz = d.z != 0 ? 1.0 / d.z : 0.0;
  int iz = d.z > 0 ? i + 1 : i, z_left = d.z > 0 ? g.nz - 1 - i : i;
  auto plane_time = [&](int k) { return d.z != 0 ? (k * g.dz - p.z) * inv_dz : kInf; };
  // Cylinders: inf once none is left in this monotone part, so j stays in [0, nr).
  auto next_r = [&](int jj) {
    if constexpr (Dir == 0) {
      return kInf;
    } else if constexpr (Dir < 0) {
      if (jj == 0) return kInf;
      const double R = g.r_edge(jj), R2 = R * R;
      return R2 * tr.b2 > tr.cr2 ? tr.entry_time(R2) : kInf;
    } else {
      if (jj + 1 >= g.nr) return kInf;  // the outer edge is tb itself
      const double R = g.r_edge(jj + 1);
      return tr.exit_time(R * R);
    }
  };
  double* row = bins + static_cast<size_t>(i) * g.nr;
  const long row_step = static_cast<long>(di) * g.nr;
  double tz = plane_time(iz), trr = next_r(j), t = ta;
  for (;;) {
    if (tz <= trr) {
      if (tz >= tb) break;
      if (tz > t) row[j] += w * (tz - t), t = tz;
      if (z_left-- == 0) return;  // rounding: the z exit came before tb
      row += row_step;
      iz += di;
      tz = plane_time(iz);
    } else {
      if (trr >= tb) break;
      if (trr > t) row[j] += w * (trr - t), t = trr;
      j += Dir;
      trr = next_r(j);
    }
  }
  if (tb > t) row[j] += w * (tb - t);
}

}  // namespace

void score_track(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* bins) {
  // Clip to the slab 0 <= z <= z_max.
  double t0 = 0, t1 = L;
  if (d.z > 0) {
    t0 = std::max(t0, -p.z / d.z);
    t1 = std::min(t1, (g.z_max - p.z) / d.z);
  } else if (d.z < 0) {
    t0 = std::max(t0, (g.z_max - p.z) / d.z);
    t1 = std::min(t1, -p.z / d.z);
  } else if (!(p.z >= 0 && p.z < g.z_max)) {
    return;
  }
  if (!(t1 > t0)) return;
  Transverse tr;
  tr.a2 = p.x * p.x + p.y * p.y;
  tr.b2 = d.x * d.x + d.y * d.y;
  // Below 1e-30 the radius changes by < 1e-15 per unit length: treat as parallel.
  if (tr.b2 < 1e-30) {
    if (tr.a2 >= g.r_max2) return;
    walk<0>(g, p, d, tr, t0, t1, tr.a2, w, bins);
    return;
  }
  tr.ab = p.x * d.x + p.y * d.y;
  const double cr = p.x * d.y - p.y * d.x;
  tr.cr2 = cr * cr;
  if (tr.cr2 >= g.r_max2 * tr.b2) return;  // closest approach outside r_max
  // Clip to the cylinder r <= r_max: t between the entry and the exit.
  const double t_exit = tr.exit_time(g.r_max2);
  const double t_entry = tr.a2 > g.r_max2 ? tr.entry_time(g.r_max2) : -kInf;
  t0 = std::max(t0, t_entry);
  t1 = std::min(t1, t_exit);
  if (!(t1 > t0)) return;
  const double ts = -tr.ab / tr.b2;  // closest approach to the axis
  auto r2_at = [&](double t) {
    const double x = p.x + d.x * t, y = p.y + d.y * t;
    return std::min(x * x + y * y, g.r_max2);
  };
  if (t0 < ts) walk<-1>(g, p, d, tr, t0, std::min(t1, ts), r2_at(t0), w, bins);
  if (t1 > ts) {
    // From the closest approach itself the radius is known without cancellation.
    const double ta = std::max(t0, ts);
    walk<1>(g, p, d, tr, ta, t1, ta == ts ? tr.cr2 / tr.b2 : r2_at(ta), w, bins);
  }
}

void score_planes(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* m0, double* m2,
                  double* m0_in, double* m2_in) {
  if (d.z == 0) return;
  const double za = p.z, zb = std::isfinite(L) ? p.z + d.z * L : (d.z > 0 ? kInf : -kInf);
  // Clamping the ends to [-dz, z_max + dz] keeps the index arithmetic in range.
  const double lo_cut = -g.dz, hi_cut = g.z_max + g.dz;
  auto idx = [&](double z) { return static_cast<int>(std::floor(std::clamp(z, lo_cut, hi_cut) / g.dz)); };
  int lo, hi;  // plane indices to score, inclusive
  if (d.z > 0) {  // z_a <= i dz < z_b
    if (za > g.z_max || zb <= 0) return;
    lo = std::max(0, idx(za));
    while (lo * g.dz < za) ++lo;
    while (lo > 0 && (lo - 1) * g.dz >= za) --lo;
    hi = std::min(g.nz, idx(zb) + 1);
    while (hi >= lo && hi * g.dz >= zb) --hi;
  } else {  // z_b < i dz <= z_a
    if (za < 0 || zb >= g.z_max) return;
    hi = std::min(g.nz, idx(za) + 1);
    while (hi >= 0 && hi * g.dz > za) --hi;
    lo = std::max(0, idx(zb));
    while (lo <= hi && lo * g.dz <= zb) ++lo;
  }
  const double sign = d.z > 0 ? 1.0 : -1.0, inv = 1.0 / d.z, ws = w * sign;
  for (int i = lo; i <= hi; ++i) {
    const double t = (i * g.dz - p.z) * inv;
    const double x = p.x + d.x * t, y = p.y + d.y * t;
    const double r2 = x * x + y * y;
    m0[i] += ws;
    m2[i] += ws * r2;
    if (m0_in && r2 < g.r_max2) {
      m0_in[i] += ws;
      m2_in[i] += ws * r2;
    }
  }
}

}  // namespace bs::pc
