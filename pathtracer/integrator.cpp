#include "pathtracer/integrator.h"

#include <array>

#include "pathtracer/join_pool.h"
#include "pathtracer/join_resample.h"


namespace bs::pt {

struct Integrator::SegmentSamplers {
  std::optional<Equiangular> eq;
  std::optional<BeamProfile> bp;
  double pdf(double t) const {
    return (eq && eq->valid() ? eq->pdf(t) : 0.0) + (bp && bp->valid() ? bp->pdf(t) : 0.0);
  }
};

Integrator::Integrator(const TracingContext& ctx, const std::vector<BeamLine>& lines, const Camera& cam,
                       uint64_t splats_per_pass, uint64_t light_paths_per_pass, const CameraGuide& guide,
                       const LightGuide& light_guide)
    : ctx_(ctx),
      lines_(lines),
      cam_(cam),
      n_splat_(static_cast<double>(splats_per_pass)),
      n_light_(static_cast<double>(light_paths_per_pass)),
      joins_(ctx.options.joins && ctx.medium_present && ctx.options.max_depth >= 2),
      guide_(guide),
      thin_(ctx.phase(), ctx.options.join_thinning),
      light_guide_(light_guide),
      candidates_(joins_ && ctx.options.join_pool ? resampled_join_candidates(ctx.options, ctx) : 0),
      resample_(candidates_ > 0),
      ris_tab_(ctx.phase(), resample_ ? 1.0 : 0.0) {
  const Medium& m = ctx.medium();
  if (ctx.options.join_range > 0 && m.sigma_t > 0)
    thin_.set_range(ctx.options.join_range / m.sigma_t, m.density.homogeneous() ? m.sigma_t * m.density.rho0 : 0.0);
}

double Integrator::segment_density(const PathVertex& o, const BeamLine& l, const Ray& r, double t0, double t1,
                                   double t, double dist_pdf, const SegmentSamplers* seg) const {
  const PathTracerOptions& opt = ctx_.options;
  double p = opt.distance_nee ? dist_pdf : 0.0;
  if (seg) {
    p += seg->pdf(t);
  } else {
    if (opt.equiangular) p += Equiangular(r, t0, t1, l.beam().position()).pdf(t);
    if (l.use_bp()) p += BeamProfile(r, t0, t1, l.beam()).pdf(t);
  }
  return p * o.pdir(r.d, ctx_.phase());
}

double Integrator::line_density(const PathVertex& o, const BeamLine& l, const Vec3& w, double s, double beam_s1,
                                double t, const LinePoint* line) const {
  if (!l.use_line() || o.kind == PathVertex::Kind::Camera) return 0.0;
  if (line) return line->pdf * t * t;
  const Ray r{l.beam().position(), w};
  const auto [s0, s1] = ctx_.medium_interval(r, beam_s1);
  return l.beam().pdf_emission(w) * Equiangular(r, s0, s1, o.x).pdf(s) / (s * s) * t * t;
}

double Integrator::last_vertex_density(const PathVertex& o, const BeamLine& l, const Vec3& y) const {
  Vec3 w_path = y - o.x;
  const double t = length(w_path);
  if (!(t > 0)) return 0.0;
  w_path = w_path / t;
  if (l.beam().is_delta()) return l.pdf_axis(o.x, y);
  const Ray r{o.x, w_path};
  const auto [t0, t1] = ctx_.medium_interval(r, ctx_.hit_distance(r, o.tmin()));
  Vec3 w = y - l.beam().position();
  const double s = length(w);
  if (!(s > 0)) return 0.0;
  w = w / s;
  const double beam_s1 = ctx_.hit_distance(Ray{l.beam().position(), w}, 0.0);
  const double dist_pdf = ctx_.medium().sigma_t * ctx_.medium().rho(y) * ctx_.transmittance(o.x, y);
  return (segment_density(o, l, r, t0, t1, t, dist_pdf, nullptr) + line_density(o, l, w, s, beam_s1, t, nullptr)) /
         (t * t);
}

double Integrator::camera_share(const PathVertex& o, const CameraPath& cp, double f_o, double phase_y, double T_oy,
                                double t, double pl_k, double pc_C) const {
  if (!cp.active || o.kind != PathVertex::Kind::Medium) return 1.0;
  const int k = o.depth + 1;
  if (k > kMaxMisVertices) return 1.0;
  MisPath P;
  P.k = k;
  P.F = cp.F;
  P.joins = joins_;
  for (int m = 1; m < k; ++m) P.pc[m] = cp.rec[m].pc;
  for (int m = 1; m <= k - 3; ++m) P.pl[m] = cp.pl_fixed(m);
  const CameraPath::Rec& r = cp.rec[k - 1];
  if (k >= 3) P.pl[k - 2] = f_o * cp.rec[k - 2].sr * r.T_back / (r.d_back * r.d_back);
  P.pl[k - 1] = phase_y * r.sr * T_oy / (t * t);
  P.pl[k] = pl_k;
  P.pc_C = pc_C;
  return P.share(k);
}

double Integrator::connect_medium(const PathVertex& o, const CameraPath& cp, const BeamLine& l, const Vec3& y,
                                  const LinePoint* line, const SegmentSamplers* seg, Sampler& rr) const {
  const Medium& m = ctx_.medium();
  const BeamLight& b = l.beam();
  Vec3 w_path = y - o.x;
  const double t = length(w_path);
  if (!(t > 0)) return 0.0;
  w_path = w_path / t;
  Vec3 w = y - b.position();
  const double s = length(w);
  if (!(s > 0)) return 0.0;
  w = w / s;
  // Russian roulette on connections whose two scattering angles are both far
  // from the phase function's peak (join_thinning.h), medium vertices only.
  double keep = 1;
  if (thin_.on() && o.kind == PathVertex::Kind::Medium) {
    const double r = thin_.roulette(static_cast<float>(dot(w_path, -o.wo)), static_cast<float>(dot(w, -w_path)),
                                    rr.next_u32() * 0x1p-32);
    if (r == 0) return 0.0;
    keep = 1 / r;
  }
  const double fx = o.f(w_path, ctx_.phase());
  if (!(fx > 0)) return 0.0;
  const double I = b.intensity(w);
  if (!(I > 0)) return 0.0;

  // Visibility and the segment extent the other strategies would have used.
  double seg_t0 = 0, seg_t1 = 0, beam_s1 = kInf;
  const Ray r{o.x, w_path};
  if (line) {
    const double th = ctx_.hit_distance(r, o.tmin());
    if (th < t) return 0.0;
    std::tie(seg_t0, seg_t1) = ctx_.medium_interval(r, th);
  } else if (!ctx_.geometry.empty()) {
    beam_s1 = ctx_.hit_distance(Ray{b.position(), w}, 0.0);
    if (beam_s1 < s) return 0.0;
  }
  const double rho = m.rho(y);
  const double T_xy = ctx_.transmittance(o.x, y);
  const double T_ly = ctx_.transmittance(b.position(), y);
  const double phase_y = ctx_.phase().eval(w, -w_path);
  const double num = o.beta / keep * fx * T_xy * m.sigma_s * rho * phase_y * I * T_ly / (s * s);
  if (!(num > 0)) return 0.0;

  // Denominator: every camera strategy's density at y, in measure t^2 dV (the
  // segment strategies' t-densities times pdir and the survival probability
  // q, the volume densities times t^2): the balance heuristic among them.
  const double dist_pdf = m.sigma_t * rho * T_xy;
  const double segment = o.q > 0 ? segment_density(o, l, r, seg_t0, seg_t1, t, dist_pdf, seg) : 0.0;
  const double on_line = line_density(o, l, w, s, beam_s1, t, line);
  double den = o.q * segment + on_line;
  if (l.use_line() && o.kind == PathVertex::Kind::Camera) {
    // Light tracing (splat.h): n_splat points per pass, in this pixel's measure
    // (the camera ray's direction density is 1 / (pixel_area cos^3)).
    const double c = dot(w_path, cam_.forward());
    den += n_splat_ * l.pdf(o.x, y) * cam_.pixel_area() * c * c * c * t * t;
  }
  if (!(den > 0)) return 0.0;
  // The share against light subpaths (path_mis.h): densities without Russian roulette.
  const double pl_k = b.pdf_emission(w) / (s * s) * m.sigma_t * rho * T_ly;
  return num / den * camera_share(o, cp, fx, phase_y, T_xy, t, pl_k, (segment + on_line) / (t * t));
}

double Integrator::connect_pencil(const PathVertex& o, const CameraPath& cp, const BeamLine& l,
                                  const LinePoint& p) const {
  const Medium& m = ctx_.medium();
  Vec3 w_path = p.y - o.x;
  const double t = length(w_path);
  if (!(t > 0) || !(p.pdf > 0)) return 0.0;
  w_path = w_path / t;
  const double fx = o.f(w_path, ctx_.phase());
  if (!(fx > 0)) return 0.0;
  if (!ctx_.geometry.empty() && ctx_.geometry.occluded(Ray{o.x, w_path}, o.tmin(), t)) return 0.0;
  const double rho = m.rho(p.y), phase_y = ctx_.phase().eval(p.w, -w_path);
  const double T_ly = ctx_.transmittance(l.beam().position(), p.y), T_xy = ctx_.transmittance(o.x, p.y);
  const double src = m.sigma_s * rho * phase_y * l.beam().power() * T_ly;
  // p.pdf: 1/length along the axis, as the light walk's density of p.y.
  return o.beta * fx * T_xy * src / (t * t * p.pdf) *
         camera_share(o, cp, fx, phase_y, T_xy, t, m.sigma_t * rho * T_ly, p.pdf);
}

double Integrator::connect_spot(const PathVertex& o, const PencilSpot& spot) const {
  Vec3 w_path = spot.x - o.x;
  const double t = length(w_path);
  if (!(t > 0)) return 0.0;
  w_path = w_path / t;
  const double cos_z = -dot(spot.n, w_path);
  if (!(cos_z > 0)) return 0.0;
  const double fx = o.f(w_path, ctx_.phase());
  if (!(fx > 0)) return 0.0;
  if (ctx_.geometry.occluded(Ray{o.x, w_path}, o.tmin(), t - surface_eps(spot.x))) return 0.0;
  return o.beta * fx * ctx_.transmittance(o.x, spot.x) * spot.flux * spot.albedo / kPi * cos_z / (t * t);
}

double Integrator::surface_nee(const PathVertex& x, const BeamLight& b) const {
  Vec3 w = x.x - b.position();  // light's propagation direction
  const double d = length(w);
  if (!(d > 0)) return 0.0;
  w = w / d;
  const double cos_x = -dot(x.n, w);
  if (!(cos_x > 0)) return 0.0;
  const double I = b.intensity(w);
  if (!(I > 0)) return 0.0;
  if (ctx_.geometry.occluded(Ray{x.x, -w}, surface_eps(x.x), d * (1 - 1e-7))) return 0.0;
  return x.beta * x.albedo / kPi * cos_x * I * ctx_.transmittance(b.position(), x.x) / (d * d);
}

void Integrator::vertex_strategies(const PathVertex& o, const CameraPath& cp, Sampler& s, Channels& out,
                                   bool first_medium) const {
  for (const BeamLine& l : lines_) {
    if (l.beam().is_delta()) {
      if (ctx_.medium_present) {
        const LinePoint p = l.sample(o.x, s);
        out.add(connect_pencil(o, cp, l, p), first_medium, o.depth + 1);
      }
      if (l.spot()) out.add(connect_spot(o, *l.spot()), first_medium, o.depth + 1);
    } else if (l.use_line() && ctx_.medium_present) {
      const LinePoint p = l.sample(o.x, s);
      if (p.pdf > 0) out.add(connect_medium(o, cp, l, p.y, &p, nullptr, s), first_medium, o.depth + 1);
    }
  }
}

Channels Integrator::trace(const Ray& primary, Sampler& s, const JoinPool* pool, uint64_t pixel,
                           std::vector<GuideSample>* record) const {
  // Training marks: a direction sampled at x, the total before it, and q / (beta f).
  struct Mark { Vec3 x, w; double before, scale; };
  static thread_local std::vector<Mark> marks;
  marks.clear();
  const PathTracerOptions& opt = ctx_.options;
  const Medium& m = ctx_.medium();
  Channels out;
  PathVertex o;
  o.x = primary.o;
  Ray ray = primary;
  double fdir = 1, pdir = 1;  // directional factor and density of the current segment's direction
  bool first_medium = true;
  std::array<SegmentSamplers, kMaxBeams> seg;  // the scene parser allows no more
  // The record for path_mis.h (thread-local: it is large and reused by every
  // path of the thread).
  static thread_local CameraPath cp;
  cp.n_below = 0;
  cp.active = (n_light_ > 0 || joins_) && ctx_.medium_present;
  const double c0 = dot(primary.d, cam_.forward());
  cp.F = n_light_ * cam_.pixel_area() * c0 * c0 * c0;
  // Technique X's light subpaths: the pass's pool, or the path's own (traced
  // first, from the path's stream).
  static thread_local std::vector<LightSubpath> own;
  static thread_local std::vector<SubpathRef> subs;
  const int per_beam = pool ? (resample_ ? candidates_ : opt.join_subpaths) : 1;
  subs.resize(lines_.size() * per_beam);
  if (joins_ && !pool) {
    own.resize(lines_.size());
    for (size_t b = 0; b < lines_.size(); ++b) {
      trace_join_subpath(b, s, own[b], std::min(kMaxJoinVertices, opt.max_depth - 1));
      subs[b] = own[b].ref();
    }
  }
  for (;;) {
    const auto hit = ctx_.geometry.empty() ? std::nullopt : ctx_.geometry.intersect(ray, o.tmin(), kInf);
    const double t_hit = hit ? hit->t : kInf;
    const auto [t0, t1] = ctx_.medium_interval(ray, t_hit);
    const bool scatter = ctx_.medium_present && t1 > t0;
    const bool fm_next = o.kind == PathVertex::Kind::Camera ? true : first_medium;
    // Light-targeted points on this segment.
    for (size_t i = 0; i < lines_.size(); ++i) {
      seg[i].eq.reset();
      seg[i].bp.reset();
      const BeamLight& b = lines_[i].beam();
      if (!scatter || b.is_delta()) continue;
      if (opt.equiangular) seg[i].eq.emplace(ray, t0, t1, b.position());
      if (lines_[i].use_bp()) seg[i].bp.emplace(ray, t0, t1, b);
      if (seg[i].eq && seg[i].eq->valid()) {
        const double t = seg[i].eq->sample(s.next());
        out.add(connect_medium(o, cp, lines_[i], ray.at(t), nullptr, &seg[i], s), fm_next, o.depth + 1);
      }
      if (seg[i].bp && seg[i].bp->valid()) {
        const double t = seg[i].bp->sample(s.next());
        out.add(connect_medium(o, cp, lines_[i], ray.at(t), nullptr, &seg[i], s), fm_next, o.depth + 1);
      }
    }
    // Free flight: the next vertex of the path.
    const double t = ctx_.extinction_present ? m.sample_free_flight(ray, s.next()) : kInf;
    const double carry = o.beta * fdir / (o.q * pdir);
    PathVertex n;
    n.depth = o.depth + 1;
    n.wo = -ray.d;
    if (t < t_hit) {
      n.kind = PathVertex::Kind::Medium;
      n.x = ray.at(t);
      n.beta = carry * m.albedo();
      if (n.depth == 1) first_medium = true;
      if (cp.active && n.depth <= kMaxMisVertices) {
        CameraPath::Rec& r = cp.rec[n.depth];
        r.sr = m.sigma_t * m.rho(n.x);
        r.T_back = ctx_.transmittance(o.x, n.x);
        r.d_back = t;
        r.pc = (n.depth == 1 ? 1.0 : cp.rec[n.depth - 1].pdir) * r.sr * r.T_back / (t * t);
      }
      if (!(n.beta > 0) || !ctx_.medium_present) break;
      if (opt.distance_nee)
        for (size_t i = 0; i < lines_.size(); ++i)
          if (!lines_[i].beam().is_delta())
            out.add(connect_medium(o, cp, lines_[i], n.x, nullptr, &seg[i], s), fm_next, n.depth);
    } else if (hit) {
      n.kind = PathVertex::Kind::Surface;
      n.x = ray.at(t_hit);
      n.n = hit->n;
      n.albedo = hit->albedo;
      n.beta = carry;
      if (n.depth == 1) first_medium = false;
      cp.active = false;  // path_mis.h covers medium-only paths
      if (!(n.albedo > 0) || !(n.beta > 0)) break;
      for (const BeamLine& l : lines_)
        if (!l.beam().is_delta()) out.add(surface_nee(n, l.beam()), first_medium, n.depth);
    } else {
      break;
    }
    o = n;
    if (o.depth >= opt.max_depth) break;
    if (guide_.field && o.kind == PathVertex::Kind::Medium)
      o.gd.init(guide_.find(o.x), guide_.share, -o.wo, guide_.kappa_p);
    const double expected = o.beta * (o.kind == PathVertex::Kind::Surface ? o.albedo : 1.0);
    o.q = o.depth < opt.rr_depth ? 1.0 : std::clamp(expected, 0.05, 1.0);
    if (opt.rr_tail_depth > 0 && o.depth >= opt.rr_tail_depth) o.q *= opt.rr_tail;  // options.h: the tail's roulette
    vertex_strategies(o, cp, s, out, first_medium);
    if (joins_ && cp.active && o.depth <= kMaxJoinVertices) {
      if (pool)
        for (size_t b = 0; b < lines_.size(); ++b)
          for (int k = 0; k < per_beam; ++k)
            subs[b * per_beam + k] = pool->get(b, pool->index(b, pixel, o.depth * 16 + k));
      join(o, cp, subs.data(), per_beam, s, out);
    }
    if (o.q < 1 && s.next() >= o.q) break;
    Vec3 w;
    if (o.kind == PathVertex::Kind::Medium) {
      // One-sample MIS of the phase function and the guide (guided_direction.h):
      // the draw picks one, the density is the mixture's.
      w = o.gd.sample(ctx_.phase(), o.wo, s, &fdir);
      pdir = o.pdir_medium(w, fdir);
      if (!(pdir > 0)) break;
      if (cp.active && o.depth <= kMaxMisVertices) {
        cp.rec[o.depth].pdir = pdir;
        cp.rec[o.depth].phase = fdir;
      }
      // All found from here on went along w, with the factor beta f / (q p).
      if (record && fdir > 0) marks.push_back({o.x, w, out.total, o.q / (o.beta * fdir)});
    } else {
      // Cosine-weighted hemisphere about n (Malley's method).
      const double u1 = s.next(), u2 = s.next();
      const double r = std::sqrt(u1), phi = 2 * kPi * u2;
      const double z = std::sqrt(std::max(0.0, 1 - u1));
      w = normalize(Frame(o.n).to_world({r * std::cos(phi), r * std::sin(phi), z}));
      fdir = o.albedo / kPi * z;
      pdir = z / kPi;
      if (!(pdir > 0)) break;
    }
    ray = Ray{o.x, w};
  }
  if (record)
    for (const Mark& mk : marks) {
      const double w = (out.total - mk.before) * mk.scale;  // radiance along w over its density
      if (w > 0 && std::isfinite(w) && w < 1e30)
        record->push_back({{float(mk.x.x), float(mk.x.y), float(mk.x.z)}, {float(mk.w.x), float(mk.w.y), float(mk.w.z)},
                           float(w)});
    }
  return out;
}

}  // namespace bs::pt
