#include "pathtracer/splat.h"

namespace bs::pt {

Splatter::Splatter(const TracingContext& ctx, const Camera& cam, const BeamLine& line, uint64_t samples_per_pass)
    : ctx_(ctx), cam_(cam), line_(line), n_(samples_per_pass) {
  const BeamLight& b = line.beam();
  bool medium = ctx.medium_present;
  if (b.is_delta()) {
    pencil_extent_ = line.extent(b.direction());
    medium = medium && pencil_extent_.second > pencil_extent_.first;
  } else {
    medium = medium && line.use_line();
  }
  if (!medium) n_ = 0;
  chunks_ = (n_ + kChunk - 1) / kChunk;
  if (line.spot()) chunks_ = std::max<uint64_t>(chunks_, 1);
}

bool link_to_camera(const TracingContext& ctx, const Camera& cam, const Vec3& y, CameraLink* c) {
  double px, py;
  if (!cam.project(y, &px, &py)) return false;
  const Vec3 d = y - cam.position();
  c->t = length(d);
  if (!(c->t > 0)) return false;
  c->d = d / c->t;
  const double cs = dot(c->d, cam.forward());
  if (!(cs > 0)) return false;
  c->cos3 = cs * cs * cs;
  const int ix = std::min(cam.width() - 1, static_cast<int>(px));
  const int iy = std::min(cam.height() - 1, static_cast<int>(py));
  c->pixel = static_cast<uint32_t>(iy) * static_cast<uint32_t>(cam.width()) + static_cast<uint32_t>(ix);
  c->t_end = ctx.hit_distance(Ray{cam.position(), c->d}, 0.0);
  if (c->t_end < c->t * (1 - 1e-6)) return false;
  c->T = ctx.transmittance(cam.position(), y);
  return true;
}

double Splatter::pencil_sample(uint64_t i, Sampler& s, uint32_t* pixel) const {
  const BeamLight& b = line_.beam();
  const Medium& m = ctx_.medium();
  const Ray beam_ray{b.position(), b.direction()};
  const Equiangular eq(beam_ray, pencil_extent_.first, pencil_extent_.second, cam_.position());
  if (!eq.valid()) return 0.0;
  const double u = (static_cast<double>(i) + s.next()) / static_cast<double>(n_);  // stratified
  const double sd = eq.sample(u);
  const double ps = eq.pdf(sd);
  const Vec3 y = beam_ray.at(sd);
  CameraLink c;
  if (!(ps > 0) || !link(y, &c)) return 0.0;
  *pixel = c.pixel;
  const double src = m.sigma_s * m.rho(y) * ctx_.phase().eval(b.direction(), -c.d) * b.power() *
                     ctx_.transmittance(b.position(), y);
  return src * c.T / (c.t * c.t * cam_.pixel_area() * c.cos3 * ps * static_cast<double>(n_));
}

double Splatter::lobe_sample(Sampler& s, uint32_t* pixel) const {
  const PathTracerOptions& opt = ctx_.options;
  const BeamLight& b = line_.beam();
  const Medium& m = ctx_.medium();
  const LinePoint p = line_.sample(cam_.position(), s);
  CameraLink c;
  if (!(p.pdf > 0) || !link(p.y, &c)) return 0.0;
  *pixel = c.pixel;
  const double rho = m.rho(p.y);
  const double f = m.sigma_s * rho * ctx_.phase().eval(p.w, -c.d) * b.intensity(p.w) *
                   ctx_.transmittance(b.position(), p.y) / (p.s * p.s) * c.T / (c.t * c.t);
  if (!(f > 0)) return 0.0;
  // The camera ray's strategies for the same point (integrator.cpp, camera origin).
  const Ray r{cam_.position(), c.d};
  const auto [t0, t1] = ctx_.medium_interval(r, c.t_end);
  double seg = 0;
  if (opt.distance_nee) seg += m.sigma_t * rho * c.T;
  if (opt.equiangular) seg += Equiangular(r, t0, t1, b.position()).pdf(c.t);
  if (line_.use_bp()) seg += BeamProfile(r, t0, t1, b).pdf(c.t);
  const double n = static_cast<double>(n_);
  return f / (seg / (c.t * c.t) + n * p.pdf * cam_.pixel_area() * c.cos3);
}

void Splatter::run_chunk(uint64_t chunk, Sampler& s, std::vector<Splat>& out) const {
  if (chunk == 0 && line_.spot()) {
    const PencilSpot& sp = *line_.spot();
    const Vec3 to_cam = normalize(cam_.position() - sp.x);
    const double cos_z = dot(sp.n, to_cam);
    CameraLink c;
    // The spot is a point: lift it off the surface so the visibility ray does not stop at it.
    if (cos_z > 0 && link(sp.x + to_cam * surface_eps(sp.x), &c))
      out.push_back({c.pixel, true, false,
                     sp.flux * sp.albedo / kPi * cos_z * c.T / (c.t * c.t * cam_.pixel_area() * c.cos3)});
  }
  const uint64_t i0 = chunk * kChunk, i1 = std::min(n_, i0 + kChunk);
  for (uint64_t i = i0; i < i1; ++i) {
    uint32_t pix = 0;
    const double v = line_.beam().is_delta() ? pencil_sample(i, s, &pix) : lobe_sample(s, &pix);
    if (v > 0) out.push_back({pix, false, false, v});
  }
}

}  // namespace bs::pt
