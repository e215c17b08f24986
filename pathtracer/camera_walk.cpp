// Integrator::trace(): one camera walk, as named steps. At every segment the
// beams' eq / bp points; at every vertex found by free flight (or on a
// surface) distance sampling's next-event estimate, then, where the walk
// goes on, the vertex's line / pencil strategies, the joins, Russian
// roulette and the next direction.
#include "pathtracer/integrator_detail.h"

namespace bs::pt {

Channels Integrator::trace(const Ray& primary, Sampler& s, TraceScratch& w, const JoinPool* pool, uint64_t pixel,
                           std::vector<GuideSample>* record) const {
  w.marks.clear();
  Walk k;
  k.pool = pool;
  k.pixel = pixel;
  k.o.x = primary.o;
  k.ray = primary;
  begin_walk(primary, s, w, k);
  for (;;) {
    const auto hit = ctx_.geometry.empty() ? std::nullopt : ctx_.geometry.intersect(k.ray, k.o.tmin(), kInf);
    const bool fm_next = k.o.kind == PathVertex::Kind::Camera ? true : k.first_medium;
    segment_points(k, w, s, hit ? hit->t : kInf, fm_next);
    if (!next_vertex(k, w, s, hit, fm_next)) break;
    if (k.o.depth >= ctx_.options.max_depth) break;
    set_survival(k.o);
    vertex_strategies(k.o, w.cp, s, k.out, k.first_medium);
    join_at(k, w, s);
    if (k.o.q < 1 && s.next() >= k.o.q) break;
    if (!next_direction(k, w, s, record != nullptr)) break;
  }
  if (record) emit_training(k, w, *record);
  return k.out;
}

// The MIS record's start, and technique X's light subpaths: the pass's pool,
// or the path's own (traced first, from the path's stream).
void Integrator::begin_walk(const Ray& primary, Sampler& s, TraceScratch& w, Walk& k) const {
  const PathTracerOptions& opt = ctx_.options;
  CameraPath& cp = w.cp;
  cp.n_below = 0;
  cp.active = (n_light_ > 0 || joins_) && ctx_.medium_present;
  const double c0 = dot(primary.d, cam_.forward());
  cp.F = n_light_ * cam_.pixel_area() * c0 * c0 * c0;
  k.per_beam = k.pool ? (resample_ ? candidates_ : opt.join_subpaths) : 1;
  w.subs.resize(lines_.size() * k.per_beam);
  if (joins_ && !k.pool) {
    w.own.resize(lines_.size());
    for (size_t b = 0; b < lines_.size(); ++b) {
      trace_join_subpath(b, s, w.own[b], std::min(kMaxJoinVertices, opt.max_depth - 1));
      w.subs[b] = w.own[b].ref();
    }
  }
}

// Light-targeted points (eq, bp) on the segment leaving k.o, up to t_hit.
void Integrator::segment_points(Walk& k, TraceScratch& w, Sampler& s, double t_hit, bool fm_next) const {
  const auto [t0, t1] = ctx_.medium_interval(k.ray, t_hit);
  const bool scatter = ctx_.medium_present && t1 > t0;
  for (size_t i = 0; i < lines_.size(); ++i) {
    SegmentSamplers& seg = k.seg[i];
    seg.eq.reset();
    seg.bp.reset();
    const BeamLight& b = lines_[i].beam();
    if (!scatter || b.is_delta()) continue;
    if (ctx_.options.equiangular) seg.eq.emplace(k.ray, t0, t1, b.position());
    if (lines_[i].use_bp()) seg.bp.emplace(k.ray, t0, t1, b);
    if (seg.eq && seg.eq->valid()) {
      const double t = seg.eq->sample(s.next());
      k.out.add(connect_medium(k.o, w.cp, lines_[i], k.ray.at(t), nullptr, &seg, s), fm_next, k.o.depth + 1);
    }
    if (seg.bp && seg.bp->valid()) {
      const double t = seg.bp->sample(s.next());
      k.out.add(connect_medium(k.o, w.cp, lines_[i], k.ray.at(t), nullptr, &seg, s), fm_next, k.o.depth + 1);
    }
  }
}

// Free flight to the walk's next vertex (medium or surface) with its
// next-event estimates; false where the walk ends.
bool Integrator::next_vertex(Walk& k, TraceScratch& w, Sampler& s, const std::optional<SurfaceHit>& hit,
                             bool fm_next) const {
  const Medium& m = ctx_.medium();
  const double t_hit = hit ? hit->t : kInf;
  const double t = ctx_.extinction_present ? m.sample_free_flight(k.ray, s.next()) : kInf;
  const double carry = k.o.beta * k.fdir / (k.o.q * k.pdir);
  CameraPath& cp = w.cp;
  PathVertex n;
  n.depth = k.o.depth + 1;
  n.wo = -k.ray.d;
  if (t < t_hit) {
    n.kind = PathVertex::Kind::Medium;
    n.x = k.ray.at(t);
    n.beta = carry * m.albedo();
    if (n.depth == 1) k.first_medium = true;
    if (cp.active && n.depth <= kMaxMisVertices) {
      CameraPath::Rec& r = cp.rec[n.depth];
      r.sr = m.sigma_t * m.rho(n.x);
      r.T_back = ctx_.transmittance(k.o.x, n.x);
      r.d_back = t;
      r.pc = vertex_density(n.depth == 1 ? 1.0 : cp.rec[n.depth - 1].pdir, r.sr, r.T_back, t);
    }
    if (!(n.beta > 0) || !ctx_.medium_present) return false;
    if (ctx_.options.distance_nee)
      for (size_t i = 0; i < lines_.size(); ++i)
        if (!lines_[i].beam().is_delta())
          k.out.add(connect_medium(k.o, cp, lines_[i], n.x, nullptr, &k.seg[i], s), fm_next, n.depth);
  } else if (hit) {
    n.kind = PathVertex::Kind::Surface;
    n.x = k.ray.at(t_hit);
    n.n = hit->n;
    n.albedo = hit->albedo;
    n.beta = carry;
    if (n.depth == 1) k.first_medium = false;
    cp.active = false;  // path_mis.h covers medium-only paths
    if (!(n.albedo > 0) || !(n.beta > 0)) return false;
    for (const BeamLine& l : lines_)
      if (!l.beam().is_delta()) k.out.add(surface_nee(n, l.beam()), k.first_medium, n.depth);
  } else {
    return false;
  }
  k.o = n;
  return true;
}

// The vertex's guide and its survival probability q.
void Integrator::set_survival(PathVertex& o) const {
  const PathTracerOptions& opt = ctx_.options;
  if (guide_.field && o.kind == PathVertex::Kind::Medium) o.gd.init(guide_.find(o.x), guide_.share, -o.wo, guide_.kappa_p);
  const double expected = o.beta * (o.kind == PathVertex::Kind::Surface ? o.albedo : 1.0);
  o.q = o.depth < opt.rr_depth ? 1.0 : std::clamp(expected, 0.05, 1.0);
  if (opt.rr_tail_depth > 0 && o.depth >= opt.rr_tail_depth) o.q *= opt.rr_tail;  // options.h: the tail's roulette
}

// Technique X at k.o: its light subpaths from the pool (a fixed hash of
// pixel, depth and beam), or the path's own.
void Integrator::join_at(Walk& k, TraceScratch& w, Sampler& s) const {
  if (!joins_ || !w.cp.active || k.o.depth > kMaxJoinVertices) return;
  if (k.pool)
    for (size_t b = 0; b < lines_.size(); ++b)
      for (int q = 0; q < k.per_beam; ++q)
        w.subs[b * k.per_beam + q] = k.pool->get(b, k.pool->index(b, k.pixel, k.o.depth * 16 + q));
  join(k.o, w, k.per_beam, s, k.out);
}

// The direction leaving k.o; false where its density is 0.
bool Integrator::next_direction(Walk& k, TraceScratch& w, Sampler& s, bool training) const {
  PathVertex& o = k.o;
  Vec3 d;
  if (o.kind == PathVertex::Kind::Medium) {
    // One-sample MIS of the phase function and the guide (guided_direction.h):
    // the draw picks one, the density is the mixture's.
    d = o.gd.sample(ctx_.phase(), o.wo, s, &k.fdir);
    k.pdir = o.pdir_medium(d, k.fdir);
    if (!(k.pdir > 0)) return false;
    if (w.cp.active && o.depth <= kMaxMisVertices) w.cp.set_direction(o.depth, k.pdir, k.fdir);
    // All found from here on went along d, with the factor beta f / (q p).
    if (training && k.fdir > 0) w.marks.push_back({o.x, d, k.out.total, o.q / (o.beta * k.fdir)});
  } else {
    // Cosine-weighted hemisphere about n (Malley's method).
    const double u1 = s.next(), u2 = s.next();
    const double r = std::sqrt(u1), phi = 2 * kPi * u2;
    const double z = std::sqrt(std::max(0.0, 1 - u1));
    d = normalize(Frame(o.n).to_world({r * std::cos(phi), r * std::sin(phi), z}));
    k.fdir = o.albedo / kPi * z;
    k.pdir = z / kPi;
    if (!(k.pdir > 0)) return false;
  }
  k.ray = Ray{o.x, d};
  return true;
}

// The camera-guide training samples of the walk's marks.
void Integrator::emit_training(const Walk& k, const TraceScratch& w, std::vector<GuideSample>& record) const {
  for (const TraceScratch::Mark& mk : w.marks) {
    const double v = (k.out.total - mk.before) * mk.scale;  // radiance along w over its density
    if (v > 0 && std::isfinite(v) && v < 1e30)
      record.push_back({{float(mk.x.x), float(mk.x.y), float(mk.x.z)}, {float(mk.w.x), float(mk.w.y), float(mk.w.z)},
                        float(v)});
  }
}

}  // namespace bs::pt
