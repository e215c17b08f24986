#include "pathtracer/light_tracer.h"


namespace bs::pt {

LightTracer::LightTracer(const TracingContext& ctx, const Camera& cam, const BeamLine& line,
                         const Integrator& camera_side, uint64_t paths_per_pass)
    : ctx_(ctx), cam_(cam), line_(line), camera_side_(camera_side), n_(paths_per_pass) {
  // Only multiple scattering in the medium is light-traced: nothing to do without it.
  if (!ctx.medium_present || ctx.options.max_depth < 2) n_ = 0;
  chunks_ = (n_ + kChunk - 1) / kChunk;
}

void LightTracer::run_chunk(uint64_t chunk, Sampler& s, std::vector<Splat>& out) const {
  static thread_local LightSubpath sub;  // large: one per thread, reused
  const uint64_t i0 = chunk * kChunk, i1 = std::min(n_, i0 + kChunk);
  for (uint64_t i = i0; i < i1; ++i) trace(s, sub, out);
}

void LightTracer::trace(Sampler& s, LightSubpath& sub, std::vector<Splat>& out) const {
  const PhaseFunction& ph = ctx_.phase();
  const double n = static_cast<double>(n_), A = cam_.pixel_area();
  const int max_j = std::min(ctx_.options.max_depth, kMaxMisVertices);
  double pc_C3 = 0;  // pc_C of y_1 reached from y_2 after y_3
  sub.n = 0;
  walk_light(ctx_, line_.beam(), max_j, s, [&](int j, const LightVertex& v) {
    sub.store(j, v, camera_side_.camera_guide());
    if (j == 1) return true;
    if (j == 3) {
      pc_C3 = camera_side_.last_vertex_density(camera_side_.medium_vertex(sub.v[2].y, v.din), line_, sub.v[1].y);
    }
    // Connect y_j to the camera: the path x_1 .. x_k = y_j .. y_1.
    CameraLink c;
    if (!link_to_camera(ctx_, cam_, v.y, &c) || !(c.T > 0)) return true;
    const double p1 = ph.eval(v.din, -c.d);
    if (!(p1 > 0)) return true;
    MisPath P;
    P.k = j;
    P.F = n * A * c.cos3;
    P.joins = camera_side_.joins();
    sub.ref().fill_fixed(P, 0, j);
    P.pc[1] = v.sr * c.T / (c.t * c.t);
    if (j >= 3) {
      const double pd = camera_side_.camera_guide().pdf(sub.v[j].cell, -c.d, -v.din, p1);
      P.pc[2] = pd * sub.v[j - 1].sr * v.T_in / (v.t_in * v.t_in);
      P.pc_C = pc_C3;
    } else {
      // x_1 = y_2 as the camera path sees it
      P.pc_C = camera_side_.last_vertex_density(camera_side_.medium_vertex(v.y, -c.d), line_, sub.v[1].y);
    }
    const double value = v.beta * p1 * c.T / (c.t * c.t * A * c.cos3 * n) * P.share(0);
    if (value > 0) out.push_back({c.pixel, false, true, value});
    return true;
  }, camera_side_.light_guide());
}

}  // namespace bs::pt
