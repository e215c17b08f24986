#pragma once
// One light subpath from a beam: direction by the beam's profile, distances
// by free flight, directions by the phase function (or, with a light guide,
// guided_direction.h's mixture of it and the guide toward the camera),
// Russian roulette from rr_depth on.
//
// With a light guide the throughput beta carries phase / mixture density, while
// p_in and pl stay the phase function's: path_mis.h's weights may use any
// densities that every technique evaluates alike for the same path (they
// still sum to one), and these cost nothing to evaluate from the other side. Shared by light_tracer.cpp (vertices splatted to the camera)
// and bidir_connect.cpp (vertices joined to a camera path's first vertex);
// light_tracer.h has the densities both weigh it by.
#include <algorithm>

#include "pathtracer/guided_direction.h"
#include "pathtracer/path_mis.h"
#include "pathtracer/tracing_context.h"

namespace bs::pt {


struct LightVertex {
  Vec3 y;             // position
  Vec3 din;           // unit propagation direction of the light arriving at y
  double beta = 0;    // throughput over density up to and including scattering at y, W
  double p_in = 0;    // phase value at the previous vertex toward y (y_1: unused)
  double t_in = 0;    // distance from the previous vertex (y_1: from the light)
  double T_in = 0;    // transmittance from the previous vertex (y_1: from the light)
  double sr = 0;      // sigma_t rho(y), 1/length
  double pl = 0;      // the walk's density of y (path_mis.h pl): volume, or per length for y_1 on a pencil beam
  // Filled by the users of a stored subpath (LightSubpath::store), not by walk_light:
  const VmfMixture* cell = nullptr;  // the camera guide's mixture at y (guided_direction.h), if any
  double pc_rev = 0;  // the camera walk's direction density at the previous vertex toward the one before
                      // it, arriving from y (j >= 3; = p_in without guiding)
};

// Calls visit(j, v) for y_1, y_2, ... (j = scattering events so far) until
// visit returns false, j reaches max_events or the subpath ends.
template <class Visit>
void walk_light(const TracingContext& ctx, const BeamLight& b, int max_events, Sampler& s, Visit&& visit,
                const LightGuide* guide = nullptr) {
  const PathTracerOptions& opt = ctx.options;
  const Medium& m = ctx.medium();
  const PhaseFunction& ph = ctx.phase();
  LightVertex v;
  v.din = b.direction();
  double pe = 1, weight = b.power();  // weight: intensity / direction density, W
  if (!b.is_delta()) {
    const EmissionSample e = b.sample_emission(s);
    v.din = e.w;
    pe = e.pdf;
    if (!(pe > 0)) return;
    weight = b.intensity(e.w) / pe;
  }
  const Ray r1{b.position(), v.din};
  v.t_in = m.sample_free_flight(r1, s.next());
  if (!(v.t_in < ctx.hit_distance(r1, 0.0))) return;
  v.y = r1.at(v.t_in);
  v.T_in = ctx.transmittance(b.position(), v.y);
  v.sr = m.sigma_t * m.rho(v.y);
  v.pl = (b.is_delta() ? 1.0 : pe / (v.t_in * v.t_in)) * v.sr * v.T_in;
  v.beta = weight * m.albedo();  // sigma_s rho T / (sigma_t rho T)
  if (!visit(1, v)) return;
  for (int j = 1; j < max_events; ++j) {
    const double q = j < opt.rr_depth ? 1.0 : std::clamp(v.beta / weight, 0.05, 1.0);
    if (q < 1 && s.next() >= q) return;
    GuidedDirection gd;
    if (guide && guide->field) gd.init(guide->field->find(v.y), guide->share, v.din, guide->kappa_p);
    PhaseSample ps;
    ps.wo = gd.sample_forward(ph, v.din, s, &ps.value);
    ps.pdf = gd.pdf(ps.wo, ps.value);
    if (!(ps.pdf > 0)) return;
    const Ray next{v.y, ps.wo};
    const double t = m.sample_free_flight(next, s.next());
    if (!(t < ctx.hit_distance(next, 0.0))) return;
    v.y = next.at(t);
    v.din = ps.wo;
    v.p_in = ps.value;
    v.t_in = t;
    v.T_in = ctx.transmittance(next.o, v.y);
    v.sr = m.sigma_t * m.rho(v.y);
    v.pl = vertex_density(ps.value, v.sr, v.T_in, t);
    v.beta *= m.albedo() / q * (gd.g ? ps.value / ps.pdf : 1.0);  // unguided: phase value / pdf = 1
    if (!visit(j + 1, v)) return;
  }
}

}  // namespace bs::pt
