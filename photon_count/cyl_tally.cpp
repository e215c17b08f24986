#include "cyl_tally.h"

#include <algorithm>
#include <cmath>

namespace bs::pc {

CylGrid::CylGrid(const PsiGrid& g)
    : nz(g.nz), nr(g.nr), dz(g.dz()), dr(g.dr()), z_max(g.z_max), r_max(g.r_max), r_max2(g.r_max * g.r_max),
      inv_dz(1.0 / dz), inv_dr(1.0 / dr) {
  r_edges.resize(static_cast<size_t>(nr) + 1);
  for (int j = 0; j <= nr; ++j) r_edges[static_cast<size_t>(j)] = r_edge(j);
}

TrackScratch::TrackScratch(int nz, int nr)
    : tz(static_cast<size_t>(nz) + 3), tr(2 * static_cast<size_t>(nr) + 3), col(2 * static_cast<size_t>(nr) + 4) {}

namespace {

inline int z_bin(const CylGrid& g, double z) {
  // Clamped first, so the truncation is a floor (and never overflows).
  return static_cast<int>(std::clamp(z * g.inv_dz, 0.0, g.nz - 1.0));
}
inline int r_bin(const CylGrid& g, double r2) {
  return std::min(static_cast<int>(std::sqrt(r2) * g.inv_dr), g.nr - 1);
}

// z-plane crossings strictly between rows i0 and i1 (the row entered by the
// piece at t0 and the one it leaves at t1), in time order, clamped to [t0, t1].
// Returns their number n; writes tz[1..n], with the sentinels tz[0] = -inf, tz[n+1] = +inf.
inline int z_crossings(const CylGrid& g, const Vec3& p, const Vec3& d, double inv, double t0, double t1, int i0,
                       int i1, double* __restrict tz) {
  int n = 0;
  tz[0] = -kInf;
  ++tz;
  if (d.z > 0) {
    n = i1 - i0;
    for (int k = 0; k < n; ++k) tz[k] = std::clamp(((i0 + 1 + k) * g.dz - p.z) * inv, t0, t1);
  } else if (d.z < 0) {
    n = i0 - i1;
    for (int k = 0; k < n; ++k) tz[k] = std::clamp(((i0 - k) * g.dz - p.z) * inv, t0, t1);
  }
  tz[n] = kInf;
  return n;
}

// Adds w * (time in bin) along the merged crossing sequences (tz[1..nzc],
// tr[1..nrc] with -inf / +inf sentinels; col[0] = the r bin at t0, col[e] the
// bin after cylinder crossing e). Branch-free, since the crossing order is as
// good as random to a predictor; and walked from both ends at once (forward
// from t0, backward from t1, meeting in the middle), since each step waits on
// the one before: two independent chains run in the time of one. On equal
// times a z crossing comes first, in both directions.
inline void merge_walk(int nr, double* __restrict bins, const double* __restrict tz, int nzc, int di,
                       const double* __restrict tr, const int* __restrict col, int nrc, int i0, int i1, double t0,
                       double t1, double w) {
  const long step = static_cast<long>(di) * nr;
  long at_f = static_cast<long>(i0) * nr, at_b = static_cast<long>(i1) * nr;
  int jf = col[0], jb = col[nrc];
  int af = 1, bf = 1, ab = nzc, bb = nrc;  // next crossing of each family, forward and backward
  double tf = t0, tb = t1;                 // time reached by each walk
  const int n = nzc + nrc, n_fwd = n / 2, n_bwd = n - n_fwd;
  // Masks instead of ?: so that the compiler cannot turn them into branches.
  auto forward = [&] {
    const double za = tz[af], rb = tr[bf];
    const int cb = col[bf];
    const int take_z = za <= rb, mask = -take_z;
    const double t = std::min(za, rb);
    bins[at_f + jf] += w * (t - tf);
    tf = t;
    at_f += step & static_cast<long>(mask);
    jf = (jf & mask) | (cb & ~mask);
    af += take_z;
    bf += 1 - take_z;
  };
  auto backward = [&] {
    const double za = tz[ab], rb = tr[bb];
    const int cb = col[bb - 1];
    const int take_z = za > rb, mask = -take_z;
    const double t = std::max(za, rb);
    bins[at_b + jb] += w * (tb - t);
    tb = t;
    at_b -= step & static_cast<long>(mask);
    jb = (jb & mask) | (cb & ~mask);
    ab -= take_z;
    bb -= 1 - take_z;
  };
  for (int k = 0; k < n_fwd; ++k) {
    forward();
    backward();
  }
  if (n_bwd > n_fwd) backward();
  bins[at_f + jf] += w * (tb - tf);  // the bin where the two walks meet (at_f + jf == at_b + jb)
}

// What every part of one piece's scoring shares: 1/d_z and 1/|d_xy| from one division.
struct PieceGeometry {
  double a2, b2;         // |p_xy|^2, |d_xy|^2
  double inv_uz = 0;     // 1/d_z (0 if d_z = 0)
  double inv_b = 0;      // 1/|d_xy| (0 if the piece is parallel to the axis)
  bool radial;           // |d_xy|^2 >= 1e-30: r changes along the piece
  PieceGeometry(const Vec3& p, const Vec3& d)
      : a2(p.x * p.x + p.y * p.y), b2(d.x * d.x + d.y * d.y), radial(b2 >= 1e-30) {
    // Below 1e-30 the radius changes by < 1e-15 per unit length: treat as parallel.
    const double sb = radial ? std::sqrt(b2) : 0.0, prod = d.z * sb;
    if (std::abs(prod) > 1e-150) {
      const double r = 1.0 / prod;
      inv_uz = r * sb;
      inv_b = r * d.z;
    } else {
      if (d.z != 0) inv_uz = 1.0 / d.z;
      if (radial) inv_b = 1.0 / sb;
    }
  }
};

void track_part(const CylGrid& g, const Vec3& p, const Vec3& d, const PieceGeometry& pg, double L, double w,
                double* bins, TrackScratch& scratch) {
  // Clip to the slab 0 <= z <= z_max.
  double t0 = 0, t1 = L;
  if (d.z > 0) {
    t0 = std::max(t0, -p.z * pg.inv_uz);
    t1 = std::min(t1, (g.z_max - p.z) * pg.inv_uz);
  } else if (d.z < 0) {
    t0 = std::max(t0, (g.z_max - p.z) * pg.inv_uz);
    t1 = std::min(t1, -p.z * pg.inv_uz);
  } else if (!(p.z >= 0 && p.z < g.z_max)) {
    return;
  }
  if (!(t1 > t0)) return;
  double* tz = scratch.tz.data();
  if (!pg.radial) {
    if (pg.a2 >= g.r_max2) return;
    const int i0 = z_bin(g, p.z + d.z * t0), i1 = z_bin(g, p.z + d.z * t1);
    const int nzc = z_crossings(g, p, d, pg.inv_uz, t0, t1, i0, i1, tz);
    const int j = r_bin(g, pg.a2), di = d.z > 0 ? 1 : -1;
    long at = static_cast<long>(i0) * g.nr + j;
    double t_prev = t0;
    for (int k = 0; k < nzc; ++k, at += static_cast<long>(di) * g.nr) {
      bins[at] += w * (tz[1 + k] - t_prev);
      t_prev = tz[1 + k];
    }
    bins[at] += w * (t1 - t_prev);
    return;
  }
  const double ab = p.x * d.x + p.y * d.y, cr = p.x * d.y - p.y * d.x;
  const double r_min = std::abs(cr) * pg.inv_b;  // closest approach to the axis, length
  if (r_min >= g.r_max) return;
  const double ts = -ab * pg.inv_b * pg.inv_b;    // its time
  auto crossing = [&](double R) { return std::sqrt(std::max(0.0, (R - r_min) * (R + r_min))) * pg.inv_b; };
  {  // clip to the cylinder r <= r_max
    const double q = crossing(g.r_max);
    if (pg.a2 > g.r_max2) t0 = std::max(t0, ts - q);
    t1 = std::min(t1, ts + q);
  }
  if (!(t1 > t0)) return;
  auto r2_at = [&](double t) {
    const double x = p.x + d.x * t, y = p.y + d.y * t;
    return std::min(x * x + y * y, g.r_max2);
  };
  const int j0 = r_bin(g, r2_at(t0)), j1 = r_bin(g, r2_at(t1));
  int jm = std::min(j0, j1);
  if (ts > t0 && ts < t1) jm = std::min(jm, r_bin(g, r_min * r_min));
  // Cylinder crossings: falling through R_j0 .. R_{jm+1}, then rising through
  // R_{jm+1} .. R_j1, at t_s -+ q_j.
  double* tr = scratch.tr.data() + 1;  // tr[-1] and col[-1] (= j0) come first
  // col has one more entry in front: merge_walk's backward step reads the
  // (masked, unused) col[bb - 1] once it has taken every cylinder crossing.
  int* col = scratch.col.data() + 2;
  const double* R = g.r_edges.data();
  const int nd = j0 - jm, na = j1 - jm;
  for (int k = 0; k < nd; ++k) {
    tr[k] = std::clamp(ts - crossing(R[j0 - k]), t0, t1);
    col[k] = j0 - k - 1;
  }
  for (int k = 0; k < na; ++k) {
    tr[nd + k] = std::clamp(ts + crossing(R[jm + 1 + k]), t0, t1);
    col[nd + k] = jm + 1 + k;
  }
  tr[-1] = -kInf;
  col[-1] = j0;
  tr[nd + na] = kInf;
  col[nd + na] = 0;
  const int i0 = z_bin(g, p.z + d.z * t0), i1 = z_bin(g, p.z + d.z * t1);
  const int nzc = z_crossings(g, p, d, pg.inv_uz, t0, t1, i0, i1, tz);
  merge_walk(g.nr, bins, tz, nzc, d.z > 0 ? 1 : -1, tr - 1, col - 1, nd + na, i0, i1, t0, t1, w);
}

void planes_part(const CylGrid& g, const Vec3& p, const Vec3& d, const PieceGeometry& pg, double L, double w,
                 double* __restrict m0, double* __restrict m2, double* __restrict m0_in, double* __restrict m2_in) {
  if (d.z == 0) return;
  const double za = p.z, zb = std::isfinite(L) ? p.z + d.z * L : (d.z > 0 ? kInf : -kInf);
  // Clamping the ends to [-dz, z_max + dz] keeps the index arithmetic in range;
  // the index guesses are corrected against the planes' exact positions.
  const double lo_cut = -g.dz, hi_cut = g.z_max + g.dz;
  auto idx = [&](double z) {  // floor(z / dz) for z in [-dz, z_max + dz], by truncation of a positive number
    return static_cast<int>(std::clamp(z, lo_cut, hi_cut) * g.inv_dz + 1.0) - 1;
  };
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
  if (hi < lo) return;
  const double ws = d.z > 0 ? w : -w;
  // Independent iterations (vectorisable): the crossing point moves by a fixed
  // step (hx, hy) from plane to plane.
  const double t_lo = (lo * g.dz - p.z) * pg.inv_uz, h = g.dz * pg.inv_uz;
  const double x0 = p.x + d.x * t_lo, y0 = p.y + d.y * t_lo, hx = d.x * h, hy = d.y * h;
  const int n = hi - lo + 1;
  m0 += lo;
  m2 += lo;
  if (m0_in) {
    m0_in += lo;
    m2_in += lo;
    for (int k = 0; k < n; ++k) {
      const double x = x0 + k * hx, y = y0 + k * hy;
      const double r2 = x * x + y * y, v2 = ws * r2;
      const double in = r2 < g.r_max2 ? 1.0 : 0.0;
      m0[k] += ws;
      m2[k] += v2;
      m0_in[k] += in * ws;
      m2_in[k] += in * v2;
    }
  } else {
    for (int k = 0; k < n; ++k) {
      const double x = x0 + k * hx, y = y0 + k * hy;
      m0[k] += ws;
      m2[k] += ws * (x * x + y * y);
    }
  }
}

}  // namespace

void score_piece(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* bins, double* m0,
                 double* m2, double* m0_in, double* m2_in, TrackScratch& scratch) {
  const PieceGeometry pg(p, d);
  if (m0) planes_part(g, p, d, pg, L, w, m0, m2, m0_in, m2_in);
  if (bins) track_part(g, p, d, pg, L, w, bins, scratch);
}

void score_track(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* bins,
                 TrackScratch& scratch) {
  score_piece(g, p, d, L, w, bins, nullptr, nullptr, nullptr, nullptr, scratch);
}

void score_track(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* bins) {
  TrackScratch s(g.nz, g.nr);
  score_track(g, p, d, L, w, bins, s);
}

void score_planes(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* m0, double* m2,
                  double* m0_in, double* m2_in) {
  planes_part(g, p, d, PieceGeometry(p, d), L, w, m0, m2, m0_in, m2_in);
}

}  // namespace bs::pc
