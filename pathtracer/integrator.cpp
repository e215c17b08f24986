#include "pathtracer/integrator.h"

#include "pathtracer/integrator_detail.h"

namespace bs::pt {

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

double Integrator::camera_share(const PathVertex& o, const CameraPath& cp, const PathEdge& e, double pl_k,
                                double pc_C) const {
  if (!cp.active || o.kind != PathVertex::Kind::Medium) return 1.0;
  const int k = o.depth + 1;
  if (k > kMaxMisVertices) return 1.0;
  Joint c;  // x_{k-1} = o joined to x_k = y_1
  set_camera_end(c, cp, o.depth, e);
  c.pc_C = pc_C;
  return mis_path(&cp, o.depth, LightEnd{nullptr, 1, pl_k}, c, cp.F, joins_).share(k);
}

double Integrator::connect_medium(const PathVertex& o, const CameraPath& cp, const BeamLine& l, const Vec3& y,
                                  const LinePoint* line, const SegmentSamplers* seg, Sampler& rr) const {
  const Medium& m = ctx_.medium();
  const BeamLight& b = l.beam();
  PathEdge e;  // o -> y
  e.t = length(y - o.x);
  const double t = e.t;
  if (!(t > 0)) return 0.0;
  e.d = (y - o.x) / t;
  const Vec3& w_path = e.d;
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
  e.f_x = o.f(w_path, ctx_.phase());
  const double fx = e.f_x;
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
  e.T = ctx_.transmittance(o.x, y);
  e.f_y = ctx_.phase().eval(w, -w_path);
  const double T_xy = e.T, phase_y = e.f_y;
  const double T_ly = ctx_.transmittance(b.position(), y);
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
  return num / den * camera_share(o, cp, e, pl_k, (segment + on_line) / (t * t));
}

double Integrator::connect_pencil(const PathVertex& o, const CameraPath& cp, const BeamLine& l,
                                  const LinePoint& p) const {
  const Medium& m = ctx_.medium();
  PathEdge e;  // o -> p.y
  e.t = length(p.y - o.x);
  const double t = e.t;
  if (!(t > 0) || !(p.pdf > 0)) return 0.0;
  e.d = (p.y - o.x) / t;
  e.f_x = o.f(e.d, ctx_.phase());
  if (!(e.f_x > 0)) return 0.0;
  if (!ctx_.geometry.empty() && ctx_.geometry.occluded(Ray{o.x, e.d}, o.tmin(), t)) return 0.0;
  const double rho = m.rho(p.y);
  e.f_y = ctx_.phase().eval(p.w, -e.d);
  const double T_ly = ctx_.transmittance(l.beam().position(), p.y);
  e.T = ctx_.transmittance(o.x, p.y);
  const double src = m.sigma_s * rho * e.f_y * l.beam().power() * T_ly;
  // p.pdf: 1/length along the axis, as the light walk's density of p.y.
  return o.beta * e.f_x * e.T * src / (t * t * p.pdf) * camera_share(o, cp, e, m.sigma_t * rho * T_ly, p.pdf);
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

}  // namespace bs::pt
