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
#include "pathtracer/path_share.h"

namespace bs::pt {

// join_thinning.h's roulette factor of the join of o to sub's y_j (0:
// dropped); cx, cw: o.x and -o.wo as floats. Called once per join candidate
// vertex: static, so that it is inlined into the loop.
static double join_roulette(const JoinThinning& thin, const PathVertex& o, const SubpathRef& sub, int j,
                            const float* cx, const float* cw, double u) {
  // The cosines from the pool's compact float copy of the vertices where
  // there is one: the scan over candidates reads it at a fraction of the
  // memory traffic.
  float c1, c2, t, t2;
  if (sub.hot) {
    const JoinThinning::Geometry g = JoinThinning::geometry(cx, cw, sub.hot + 6 * (j - 1));
    c1 = g.c1, c2 = g.c2, t = g.t, t2 = g.t2;
  } else {
    const Vec3 d0 = sub.v[j].y - o.x;
    const Vec3 d = normalize(d0);
    c1 = static_cast<float>(dot(d, -o.wo));
    c2 = static_cast<float>(dot(sub.v[j].din, -d));
    t2 = static_cast<float>(dot(d0, d0));
    t = std::sqrt(t2);
  }
  return thin.range_on() ? thin.roulette(c1, c2, t, t2, u) : thin.roulette(c1, c2, u);
}

void Integrator::join(const PathVertex& o, TraceScratch& w, int per_beam, Sampler& s, Channels& out) const {
  const int i = o.depth;
  CameraPath& cp = w.cp;
  cp.extend_below(i);  // the camera side's fixed sums up to x_{i-2}
  const SubpathRef* subs = w.subs.data();
  const float cx[3] = {float(o.x.x), float(o.x.y), float(o.x.z)}, cw[3] = {float(-o.wo.x), float(-o.wo.y), float(-o.wo.z)};
  if (resample_ && subs[0].hot) {
    resampled_join(o, w, per_beam, cx, cw, s, out);
    return;
  }
  for (size_t sb = 0; sb < lines_.size() * per_beam; ++sb) {
    const size_t b = sb / per_beam;
    const SubpathRef& sub = subs[sb];
    const int max_j = std::min({sub.n, ctx_.options.max_depth - i, kMaxJoinVertices});
    if (!thin_.on()) {
      for (int j = 1; j <= max_j; ++j) join_vertex(o, cp, sub, b, j, 1.0 / per_beam, out);
      continue;
    }
    for (int g0 = 0; g0 < max_j; g0 += kJoinGroup) {
      // A group of vertices whose bound Q is below one is dropped whole with
      // probability 1 - Q; its vertices' roulettes below then draw u Q
      // (join_thinning.h).
      double Q = 1;
      if (sub.bound) {
        Q = std::min(1.0, thin_.group_bound(cx, cw, sub.bound + 4 * (g0 / kJoinGroup)));
        if (Q < 1 && s.next_u32() * 0x1p-32 >= Q) continue;
      }
      for (int j = g0 + 1, j1 = std::min(max_j, g0 + kJoinGroup); j <= j1; ++j) {
        // Russian roulette on joins whose two vertices do not face each other
        // (join_thinning.h), then each subpath's share of the per_beam.
        const double r = join_roulette(thin_, o, sub, j, cx, cw, s.next_u32() * 0x1p-32 * Q);
        if (r != 0) join_vertex(o, cp, sub, b, j, r / per_beam, out);
      }
    }
  }
}

void Integrator::resampled_join(const PathVertex& o, TraceScratch& w, int per_beam, const float* cx, const float* cw,
                                Sampler& s, Channels& out) const {
  const int i = o.depth;
  const float sr = static_cast<float>(w.cp.rec[i].sr);
  JoinResampler& cand = w.cand;
  const SubpathRef* subs = w.subs.data();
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
      join_vertex(o, w.cp, subs[b * per_beam + c.sb], b, c.j, 1 / (picks * per_beam * cand.pmf(m)), out);
    }
  }
}

Joint Integrator::join_densities(const PathVertex& o, const CameraPath& cp, const SubpathRef& sub, size_t b, int j,
                                 const PathEdge& e) const {
  const LightVertex& v = sub.v[j];
  Joint c;
  set_camera_end(c, cp, o.depth, e);
  c.pc_y = vertex_density(o.pdir_medium(e.d, e.f_x), v.sr, e.T, e.t);
  if (j >= 3) {
    // The camera walk's direction density at y_j toward y_{j-1}, arriving from x_i.
    const double pd_y = guide_.pdf(v.cell, -e.d, -v.din, e.f_y);
    c.pc_y1 = vertex_density(pd_y, sub.v[j - 1].sr, v.T_in, v.t_in);
    c.pc_C = sub.pc_C3;
  } else if (j == 2) {
    c.pc_C = last_vertex_density(medium_vertex(v.y, -e.d), lines_[b], sub.v[1].y);
  } else {
    c.pc_C = last_vertex_density(o, lines_[b], v.y);
  }
  return c;
}

void Integrator::join_vertex(const PathVertex& o, const CameraPath& cp, const SubpathRef& sub, size_t b, int j,
                             double weight, Channels& out) const {
  const PhaseFunction& ph = ctx_.phase();
  const int i = o.depth;
  const LightVertex& v = sub.v[j];
  PathEdge e;  // x_i -> y_j
  const Vec3 u = v.y - o.x;
  e.t = length(u);
  if (!(e.t > 0)) return;
  e.d = u / e.t;
  e.f_x = o.f(e.d, ph);
  e.f_y = ph.eval(v.din, -e.d);
  if (!(e.f_x > 0) || !(e.f_y > 0)) return;
  if (!ctx_.geometry.empty() && ctx_.geometry.occluded(Ray{o.x, e.d}, 0.0, e.t)) return;
  e.T = ctx_.transmittance(o.x, v.y);
  const double f = weight * o.beta * e.f_x * e.T / (e.t * e.t) * e.f_y * v.beta;
  if (!(f > 0)) return;
  // The path x_1 .. x_i (camera), x_{i+1} .. x_k = y_j .. y_1 (light).
  const Joint c = join_densities(o, cp, sub, b, j, e);
  if (i + j <= kMaxJoinVertices) {  // every X allowed: the closed form (path_share.h)
    const double share = join_share_closed(cp, i, sub, j, c);
    if (std::isfinite(share)) out.add(f * share, true, i + j);
    return;
  }
  out.add(f * mis_path(&cp, i, LightEnd{&sub, j}, c, cp.F, true).share(i), true, i + j);
}

}  // namespace bs::pt
