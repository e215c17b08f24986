#include "pathtracer/beam_line.h"

namespace bs::pt {

BeamLine::BeamLine(const TracingContext& ctx, const BeamLight& beam) : ctx_(&ctx), beam_(&beam) {
  const PathTracerOptions& o = ctx.options;
  const bool narrow = o.narrow_B_l <= 0 || beam.B_l() < o.narrow_B_l;
  use_bp_ = o.beam_profile && narrow && !beam.is_delta();
  use_line_ = beam.is_delta() || (o.beam_line && narrow);
  if (!beam.is_delta()) return;
  pencil_extent_ = extent(beam.direction());
  if (ctx.geometry.empty()) return;
  const Ray r{beam.position(), beam.direction()};
  if (const auto h = ctx.geometry.intersect(r, 0.0, kInf)) {
    PencilSpot sp;
    sp.x = r.at(h->t);
    sp.n = h->n;  // faces the incoming ray, i.e. the light
    sp.albedo = h->albedo;
    sp.flux = beam.power() * ctx.transmittance(beam.position(), sp.x);
    if (sp.albedo > 0 && sp.flux > 0) spot_ = sp;
  }
}

std::pair<double, double> BeamLine::extent(const Vec3& w) const {
  const Ray r{beam_->position(), w};
  return ctx_->medium_interval(r, ctx_->hit_distance(r, 0.0));
}

LinePoint BeamLine::sample(const Vec3& x, Sampler& s) const {
  LinePoint p;
  double pw = 1.0;
  if (beam_->is_delta()) {
    p.w = beam_->direction();
  } else {
    const EmissionSample e = beam_->sample_emission(s);
    p.w = e.w;
    pw = e.pdf;
  }
  const auto [s0, s1] = beam_->is_delta() ? pencil_extent_ : extent(p.w);
  const Ray r{beam_->position(), p.w};
  const Equiangular eq(r, s0, s1, x);
  const double u = s.next();
  if (!eq.valid() || !(pw > 0)) return p;
  p.s = eq.sample(u);
  p.y = r.at(p.s);
  const double ps = eq.pdf(p.s);
  if (!(p.s > 0) || !(ps > 0)) return p;
  p.pdf = beam_->is_delta() ? ps : pw * ps / (p.s * p.s);
  return p;
}

double BeamLine::pdf(const Vec3& x, const Vec3& y) const {
  if (beam_->is_delta()) return 0.0;
  const Vec3 d = y - beam_->position();
  const double s = length(d);
  if (!(s > 0)) return 0.0;
  const Vec3 w = d / s;
  const auto [s0, s1] = extent(w);
  const Equiangular eq(Ray{beam_->position(), w}, s0, s1, x);
  return beam_->pdf_emission(w) * eq.pdf(s) / (s * s);
}

double BeamLine::pdf_axis(const Vec3& x, const Vec3& y) const {
  if (!beam_->is_delta()) return 0.0;
  const Equiangular eq(Ray{beam_->position(), beam_->direction()}, pencil_extent_.first, pencil_extent_.second, x);
  return eq.valid() ? eq.pdf(length(y - beam_->position())) : 0.0;
}

}  // namespace bs::pt
