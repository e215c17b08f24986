#include "pathtracer/tracing_context.h"

#include "pathtracer/gaussian_phase_fast.h"

namespace bs::pt {

TracingContext::TracingContext(const Scene& s, const Geometry& g, const PathTracerOptions& o)
    : scene(s), geometry(g), options(o), fast_phase(make_fast_phase(*s.phase)) {
  const DensityProfile& d = s.medium.density;
  bool any_density = true;
  if (d.kind == DensityProfile::Kind::Constant) any_density = d.rho0 > 0;
  if (d.kind == DensityProfile::Kind::Exponential) any_density = d.rho0 > 0;
  if (d.kind == DensityProfile::Kind::Table) {
    any_density = false;
    for (double r : d.knot_rho) any_density = any_density || r > 0;
  }
  extinction_present = s.medium.sigma_t > 0 && any_density;
  medium_present = extinction_present && s.medium.sigma_s > 0;
}

std::pair<double, double> TracingContext::medium_interval(const Ray& r, double tmax) const {
  if (!extinction_present) return {0.0, 0.0};
  const DensityProfile& d = scene.medium.density;
  double t0 = 0, t1 = tmax;
  if (d.bounded()) {
    const double mu = dot(r.d, d.axis), h0 = dot(r.o, d.axis);
    if (std::abs(mu) < 1e-300) {
      if (h0 < d.h_min || h0 > d.h_max) return {0.0, 0.0};
    } else {
      double a = (d.h_min - h0) / mu, b = (d.h_max - h0) / mu;
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
    }
  }
  return {t0, t1};
}

double TracingContext::hit_distance(const Ray& r, double tmin) const {
  if (geometry.empty()) return kInf;
  const auto h = geometry.intersect(r, tmin, kInf);
  return h ? h->t : kInf;
}

double TracingContext::transmittance(const Vec3& a, const Vec3& b) const {
  if (!extinction_present) return 1.0;
  const Vec3 d = b - a;
  const double len = length(d);
  if (!(len > 0)) return 1.0;
  return scene.medium.transmittance(Ray{a, d / len}, 0, len);
}

}  // namespace bs::pt
