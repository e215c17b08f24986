#include "pathtracer/integrator.h"

#include <array>

namespace bs::pt {

struct Integrator::Origin {
  enum class Kind { Camera, Medium, Surface };
  Kind kind = Kind::Camera;
  Vec3 x;
  Vec3 n;             // surface: unit normal on the side the path arrived from
  double albedo = 0;  // surface: diffuse reflectance
  Vec3 wo;            // propagation direction of the light leaving x toward the previous vertex
  double beta = 1;    // path throughput up to x, including x's albedo, excluding its directional factor
  double q = 1;       // probability that the path continues from x (0: it ends here)
  int depth = 0;      // scattering events up to and including x (0: the camera)

  // Directional factor toward path direction w (phase value or BRDF x cosine); 1 at the camera.
  double f(const Vec3& w, const PhaseFunction& p) const {
    if (kind == Kind::Medium) return p.eval(-w, wo);
    if (kind == Kind::Surface) return std::max(0.0, dot(n, w)) * albedo / kPi;
    return 1.0;
  }
  // Density of the direction sampling at x (solid angle).
  double pdir(const Vec3& w, const PhaseFunction& p) const {
    if (kind == Kind::Medium) return p.eval(-w, wo);
    if (kind == Kind::Surface) return std::max(0.0, dot(n, w)) / kPi;
    return 1.0;
  }
  double tmin() const { return kind == Kind::Surface ? surface_eps(x) : 0.0; }
};

struct Integrator::SegmentSamplers {
  std::optional<Equiangular> eq;
  std::optional<BeamProfile> bp;
  double pdf(double t) const {
    return (eq && eq->valid() ? eq->pdf(t) : 0.0) + (bp && bp->valid() ? bp->pdf(t) : 0.0);
  }
};

Integrator::Integrator(const TracingContext& ctx, const std::vector<BeamLine>& lines, const Camera& cam,
                       uint64_t splats_per_pass)
    : ctx_(ctx), lines_(lines), cam_(cam), n_splat_(static_cast<double>(splats_per_pass)) {}

double Integrator::connect_medium(const Origin& o, const BeamLine& l, const Vec3& y, const LinePoint* line,
                                  const SegmentSamplers* seg) const {
  const PathTracerOptions& opt = ctx_.options;
  const Medium& m = ctx_.medium();
  const BeamLight& b = l.beam();
  Vec3 w_path = y - o.x;
  const double t = length(w_path);
  if (!(t > 0)) return 0.0;
  w_path = w_path / t;
  const double fx = o.f(w_path, ctx_.phase());
  if (!(fx > 0)) return 0.0;
  Vec3 w = y - b.position();
  const double s = length(w);
  if (!(s > 0)) return 0.0;
  w = w / s;
  const double I = b.intensity(w);
  if (!(I > 0)) return 0.0;

  // Visibility and the segment extent the other strategies would have used.
  double seg_t0 = 0, seg_t1 = 0, beam_s1 = kInf;
  if (line) {
    const Ray r{o.x, w_path};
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
  const double num = o.beta * fx * T_xy * m.sigma_s * rho * ctx_.phase().eval(w, -w_path) * I * T_ly / (s * s);
  if (!(num > 0)) return 0.0;

  // Denominator: sum of all strategies' densities at y, in measure t^2 dV
  // (the segment strategies' t-densities times q pdir, the line's volume density times t^2).
  double seg_pdf = 0;
  if (o.q > 0) {
    if (opt.distance_nee) seg_pdf += m.sigma_t * rho * T_xy;
    if (seg) {
      seg_pdf += seg->pdf(t);
    } else if (opt.equiangular || l.use_bp()) {
      const Ray r{o.x, w_path};
      if (opt.equiangular) seg_pdf += Equiangular(r, seg_t0, seg_t1, b.position()).pdf(t);
      if (l.use_bp()) seg_pdf += BeamProfile(r, seg_t0, seg_t1, b).pdf(t);
    }
    seg_pdf *= o.q * o.pdir(w_path, ctx_.phase());
  }
  double line_pdf = 0;
  if (l.use_line() && o.kind == Origin::Kind::Camera) {
    // Light tracing (splat.h): n_splat points per pass, in this pixel's measure
    // (the camera ray's direction density is 1 / (pixel_area cos^3)).
    const double c = dot(w_path, cam_.forward());
    line_pdf = n_splat_ * l.pdf(o.x, y) * cam_.pixel_area() * c * c * c * t * t;
  } else if (l.use_line()) {
    if (line) {
      line_pdf = line->pdf;
    } else {
      const Ray r{b.position(), w};
      const auto [s0, s1] = ctx_.medium_interval(r, beam_s1);
      line_pdf = b.pdf_emission(w) * Equiangular(r, s0, s1, o.x).pdf(s) / (s * s);
    }
    line_pdf *= t * t;
  }
  const double den = seg_pdf + line_pdf;
  return den > 0 ? num / den : 0.0;
}

double Integrator::connect_pencil(const Origin& o, const BeamLine& l, const LinePoint& p) const {
  const Medium& m = ctx_.medium();
  Vec3 w_path = p.y - o.x;
  const double t = length(w_path);
  if (!(t > 0) || !(p.pdf > 0)) return 0.0;
  w_path = w_path / t;
  const double fx = o.f(w_path, ctx_.phase());
  if (!(fx > 0)) return 0.0;
  if (!ctx_.geometry.empty() && ctx_.geometry.occluded(Ray{o.x, w_path}, o.tmin(), t)) return 0.0;
  const double src = m.sigma_s * m.rho(p.y) * ctx_.phase().eval(p.w, -w_path) * l.beam().power() *
                     ctx_.transmittance(l.beam().position(), p.y);
  return o.beta * fx * ctx_.transmittance(o.x, p.y) * src / (t * t * p.pdf);
}

double Integrator::connect_spot(const Origin& o, const PencilSpot& spot) const {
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

double Integrator::surface_nee(const Origin& x, const BeamLight& b) const {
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

void Integrator::vertex_strategies(const Origin& o, Sampler& s, Channels& out, bool first_medium) const {
  for (const BeamLine& l : lines_) {
    if (l.beam().is_delta()) {
      if (ctx_.medium_present) {
        const LinePoint p = l.sample(o.x, s);
        out.add(connect_pencil(o, l, p), first_medium, o.depth + 1);
      }
      if (l.spot()) out.add(connect_spot(o, *l.spot()), first_medium, o.depth + 1);
    } else if (l.use_line() && ctx_.medium_present) {
      const LinePoint p = l.sample(o.x, s);
      if (p.pdf > 0) out.add(connect_medium(o, l, p.y, &p, nullptr), first_medium, o.depth + 1);
    }
  }
}

Channels Integrator::trace(const Ray& primary, Sampler& s) const {
  const PathTracerOptions& opt = ctx_.options;
  const Medium& m = ctx_.medium();
  Channels out;
  Origin o;
  o.x = primary.o;
  Ray ray = primary;
  double fdir = 1, pdir = 1;  // directional factor and density of the current segment's direction
  bool first_medium = true;
  std::array<SegmentSamplers, 64> seg;  // scene.cpp allows at most 64 beams
  for (;;) {
    const auto hit = ctx_.geometry.empty() ? std::nullopt : ctx_.geometry.intersect(ray, o.tmin(), kInf);
    const double t_hit = hit ? hit->t : kInf;
    const auto [t0, t1] = ctx_.medium_interval(ray, t_hit);
    const bool scatter = ctx_.medium_present && t1 > t0;
    const bool fm_next = o.kind == Origin::Kind::Camera ? true : first_medium;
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
        out.add(connect_medium(o, lines_[i], ray.at(t), nullptr, &seg[i]), fm_next, o.depth + 1);
      }
      if (seg[i].bp && seg[i].bp->valid()) {
        const double t = seg[i].bp->sample(s.next());
        out.add(connect_medium(o, lines_[i], ray.at(t), nullptr, &seg[i]), fm_next, o.depth + 1);
      }
    }
    // Free flight: the next vertex of the path.
    const double t = ctx_.extinction_present ? m.sample_free_flight(ray, s.next()) : kInf;
    const double carry = o.beta * fdir / (o.q * pdir);
    Origin n;
    n.depth = o.depth + 1;
    n.wo = -ray.d;
    if (t < t_hit) {
      n.kind = Origin::Kind::Medium;
      n.x = ray.at(t);
      n.beta = carry * m.albedo();
      if (n.depth == 1) first_medium = true;
      if (!(n.beta > 0) || !ctx_.medium_present) break;
      if (opt.distance_nee)
        for (size_t i = 0; i < lines_.size(); ++i)
          if (!lines_[i].beam().is_delta())
            out.add(connect_medium(o, lines_[i], n.x, nullptr, &seg[i]), fm_next, n.depth);
    } else if (hit) {
      n.kind = Origin::Kind::Surface;
      n.x = ray.at(t_hit);
      n.n = hit->n;
      n.albedo = hit->albedo;
      n.beta = carry;
      if (n.depth == 1) first_medium = false;
      if (!(n.albedo > 0) || !(n.beta > 0)) break;
      for (const BeamLine& l : lines_)
        if (!l.beam().is_delta()) out.add(surface_nee(n, l.beam()), first_medium, n.depth);
    } else {
      break;
    }
    o = n;
    if (o.depth >= opt.max_depth) break;
    const double expected = o.beta * (o.kind == Origin::Kind::Surface ? o.albedo : 1.0);
    o.q = o.depth < opt.rr_depth ? 1.0 : std::clamp(expected, 0.05, 1.0);
    vertex_strategies(o, s, out, first_medium);
    if (o.q < 1 && s.next() >= o.q) break;
    Vec3 w;
    if (o.kind == Origin::Kind::Medium) {
      const PhaseSample ps = ctx_.phase().sample(o.wo, s);
      w = -ps.wo;
      fdir = ps.value;
      pdir = ps.pdf;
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
  return out;
}

}  // namespace bs::pt
