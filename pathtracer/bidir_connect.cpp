// Technique X of path_mis.h: each medium vertex x_i of a camera path joined
// to every vertex of light subpaths per beam: the camera path's own one
// (pt-2), or join_subpaths of the pass's shared pool (join_pool.h). The
// joins take the long diffusive paths that neither walk alone samples well:
// those that start near the source (bright, rarely reached from the camera)
// and end near the camera (reached by light tracing only with a 1/t^2 splat).
// With join_candidates (options.h) a vertex joins subpath vertices resampled
// from a larger set of the pool's instead (join_resample.h).
#include "pathtracer/integrator.h"
#include "pathtracer/join_resample.h"

namespace bs::pt {

void Integrator::join(const PathVertex& o, CameraPath& cp, const SubpathRef* subs, int per_beam, Sampler& s,
                      Channels& out) const {
  const int i = o.depth;
  // The camera side's fixed sums up to x_{i-2} (CameraPath::below).
  if (cp.n_below == 0) {
    cp.below[0] = 0;
    cp.n_below = 1;
  }
  for (int m = cp.n_below; m <= i - 2; m = ++cp.n_below) {
    const double a = m == 1 ? (cp.F > 0 ? 1.0 : 0.0) : 1.0;
    const double inv_step = (m == 1 ? cp.F : 1.0) * cp.pl_fixed(m) / cp.rec[m].pc;
    cp.below[m] = (cp.below[m - 1] + a) * inv_step;
  }
  const float cx[3] = {float(o.x.x), float(o.x.y), float(o.x.z)}, cw[3] = {float(-o.wo.x), float(-o.wo.y), float(-o.wo.z)};
  if (resample_ && subs[0].hot) {
    resampled_join(o, cp, subs, per_beam, cx, cw, s, out);
    return;
  }
  for (size_t sb = 0; sb < lines_.size() * per_beam; ++sb) {
    const size_t b = sb / per_beam;
    const SubpathRef& sub = subs[sb];
    const int max_j = std::min({sub.n, ctx_.options.max_depth - i, kMaxJoinVertices});
    for (int j = 1; j <= max_j; ++j) {
      // Russian roulette on joins whose two vertices do not face each other
      // (join_thinning.h; from the pool's compact float copy of the vertices,
      // which the scan over candidates reads at a fraction of the memory
      // traffic), then each subpath's share of the per_beam.
      double weight = 1.0 / per_beam;
      if (thin_.on()) {
        float c1, c2, t, t2;
        if (sub.hot) {
          const float* h = sub.hot + 6 * (j - 1);
          const float dx = h[0] - cx[0], dy = h[1] - cx[1], dz = h[2] - cx[2];
          t2 = dx * dx + dy * dy + dz * dz;
          const float inv = t2 > 0 ? 1 / std::sqrt(t2) : 0.0f;  // 0: no roulette (c = 0 is kept or not alike)
          c1 = (dx * cw[0] + dy * cw[1] + dz * cw[2]) * inv;
          c2 = -(dx * h[3] + dy * h[4] + dz * h[5]) * inv;
          t = t2 * inv;
        } else {
          const Vec3 u = sub.v[j].y - o.x;
          const Vec3 d = normalize(u);
          c1 = static_cast<float>(dot(d, -o.wo));
          c2 = static_cast<float>(dot(sub.v[j].din, -d));
          t2 = static_cast<float>(dot(u, u));
          t = std::sqrt(t2);
        }
        const double u = s.next_u32() * 0x1p-32;
        const double r = thin_.range_on() ? thin_.roulette(c1, c2, t, t2, u) : thin_.roulette(c1, c2, u);
        if (r == 0) continue;
        weight *= r;
      }
      join_vertex(o, cp, sub, b, j, weight, out);
    }
  }
}

void Integrator::resampled_join(const PathVertex& o, const CameraPath& cp, const SubpathRef* subs, int per_beam,
                                const float* cx, const float* cw, Sampler& s, Channels& out) const {
  const int i = o.depth;
  const float sr = static_cast<float>(cp.rec[i].sr);
  static thread_local JoinResampler cand;  // reused: no allocation per vertex
  const int picks = ctx_.options.join_subpaths;
  for (size_t b = 0; b < lines_.size(); ++b) {
    cand.clear();
    for (int q = 0; q < per_beam; ++q) {
      const SubpathRef& sub = subs[b * per_beam + q];
      const int max_j = std::min({sub.n, ctx_.options.max_depth - i, kMaxJoinVertices});
      for (int j = 1; j <= max_j; ++j) {
        const float* h = sub.hot + 6 * (j - 1);
        const float dx = h[0] - cx[0], dy = h[1] - cx[1], dz = h[2] - cx[2];
        const float t2 = dx * dx + dy * dy + dz * dz;
        if (!(t2 > 0)) continue;  // its join is 0 (join_vertex): no candidate
        const float t = std::sqrt(t2), inv = 1 / t;
        const float c1 = (dx * cw[0] + dy * cw[1] + dz * cw[2]) * inv, c2 = -(dx * h[3] + dy * h[4] + dz * h[5]) * inv;
        cand.add(q, j, ris_tab_.bound(c1) * ris_tab_.bound(c2) * std::exp(-sr * t) / t2);
      }
    }
    if (cand.size() == 0) continue;
    for (int r = 0; r < picks; ++r) {
      const size_t m = cand.sample(s.next());
      const JoinResampler::Candidate& c = cand[m];
      join_vertex(o, cp, subs[b * per_beam + c.sb], b, c.j, 1 / (picks * per_beam * cand.pmf(m)), out);
    }
  }
}

void Integrator::join_vertex(const PathVertex& o, const CameraPath& cp, const SubpathRef& sub, size_t b, int j,
                             double weight, Channels& out) const {
  const PhaseFunction& ph = ctx_.phase();
  const int i = o.depth;
  const CameraPath::Rec& ri = cp.rec[i];
  const LightVertex& v = sub.v[j];
  Vec3 u = v.y - o.x;
  const double tc = length(u);
  if (!(tc > 0)) return;
  u = u / tc;
  const double p_x = o.f(u, ph), p_y = ph.eval(v.din, -u);
  if (!(p_x > 0) || !(p_y > 0)) return;
  if (!ctx_.geometry.empty() && ctx_.geometry.occluded(Ray{o.x, u}, 0.0, tc)) return;
  const double Tc = ctx_.transmittance(o.x, v.y);
  const double f = weight * o.beta * p_x * Tc / (tc * tc) * p_y * v.beta;
  if (!(f > 0)) return;

  // The path x_1 .. x_i (camera), x_{i+1} .. x_k = y_j .. y_1 (light).
  const double pl_i = p_y * ri.sr * Tc / (tc * tc);
  const double pl_i1 = i >= 2 ? p_x * cp.rec[i - 1].sr * ri.T_back / (ri.d_back * ri.d_back) : 0.0;
  const double pc_y = o.pdir_medium(u, p_x) * v.sr * Tc / (tc * tc);  // pc of y_j (j >= 2)
  // The camera walk's direction density at y_j toward y_{j-1}, arriving from x_i (j >= 3).
  const double pd_y = j >= 3 ? guide_.pdf(v.cell, -u, -v.din, p_y) : 0.0;
  if (i + j <= kMaxJoinVertices) {
    // Every X is allowed: the balance heuristic from the fixed sums and the
    // four densities the join changes (pl_{i-1}, pl_i, pc_{i+1}, pc_{i+2}) plus pc_C.
    double below;
    if (i == 1) {
      below = (cp.F > 0 ? 1.0 : 0.0) * cp.F * pl_i / cp.rec[1].pc;
    } else {
      const double a = i == 2 ? (cp.F > 0 ? 1.0 : 0.0) : 1.0;
      const double first = (i == 2 ? cp.F : 1.0) * pl_i1 / cp.rec[i - 1].pc;
      below = ((cp.below[i - 2] + a) * first + 1) * pl_i / ri.pc;
    }
    double above;
    if (j == 1) {
      above = last_vertex_density(o, lines_[b], v.y) / v.pl;
    } else if (j == 2) {
      const PathVertex y2 = medium_vertex(v.y, -u);
      above = pc_y / v.pl * (1 + last_vertex_density(y2, lines_[b], sub.v[1].y) / sub.v[1].pl);
    } else {
      const double s1 = pd_y * sub.v[j - 1].sr * v.T_in / (v.t_in * v.t_in) / sub.v[j - 1].pl;
      above = pc_y / v.pl * (1 + s1 * (1 + sub.above[j - 2]));
    }
    const double share = 1 / (1 + below + above);
    if (std::isfinite(share)) out.add(f * share, true, i + j);
    return;
  }
  MisPath P;
  P.k = i + j;
  P.F = cp.F;
  P.joins = true;
  for (int m = 1; m <= i; ++m) P.pc[m] = cp.rec[m].pc;
  for (int m = 1; m <= i - 2; ++m) P.pl[m] = cp.pl_fixed(m);
  if (i >= 2) P.pl[i - 1] = pl_i1;
  P.pl[i] = pl_i;
  sub.fill_fixed(P, i, j);
  if (j >= 2) P.pc[i + 1] = pc_y;
  if (j >= 3) P.pc[i + 2] = pd_y * sub.v[j - 1].sr * v.T_in / (v.t_in * v.t_in);
  if (j >= 3) {
    P.pc_C = sub.pc_C3;
  } else if (j == 2) {
    const PathVertex y2 = medium_vertex(v.y, -u);
    P.pc_C = last_vertex_density(y2, lines_[b], sub.v[1].y);
  } else {
    P.pc_C = last_vertex_density(o, lines_[b], v.y);
  }
  out.add(f * P.share(i), true, P.k);
}

}  // namespace bs::pt
