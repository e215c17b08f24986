#include "pathtracer/light_tracer.h"

#include <memory>

#include "pathtracer/join_pool.h"
#include "pathtracer/path_share.h"


namespace bs::pt {

LightTracer::LightTracer(const TracingContext& ctx, const Camera& cam, const BeamLine& line,
                         const Integrator& camera_side, uint64_t paths_per_pass, size_t beam_index)
    : ctx_(ctx), cam_(cam), line_(line), camera_side_(camera_side), n_(paths_per_pass), beam_index_(beam_index) {
  // Only multiple scattering in the medium is light-traced: nothing to do without it.
  if (!ctx.medium_present || ctx.options.max_depth < 2) n_ = 0;
  chunks_ = (n_ + kChunk - 1) / kChunk;
}

void LightTracer::run_chunk(uint64_t chunk, Sampler& s, std::vector<Splat>& out) const {
  const auto sub = std::make_unique<LightSubpath>();  // large: one per chunk, reused by its paths
  const uint64_t i0 = chunk * kChunk, i1 = std::min(n_, i0 + kChunk);
  for (uint64_t i = i0; i < i1; ++i) trace(s, *sub, out);
}

void LightTracer::run_pool(const JoinPool& pool, uint64_t chunk, Sampler& s, std::vector<Splat>& out) const {
  const uint64_t i0 = chunk * kChunk, i1 = std::min<uint64_t>(n_, i0 + kChunk);
  const int max_j = std::min(ctx_.options.max_depth, kMaxMisVertices);
  for (uint64_t q = i0; q < i1; ++q) {
    const SubpathRef sub = pool.get(beam_index_, q);
    for (int j = 2; j <= std::min(sub.n, max_j); ++j) connect(sub, j, s, out);
  }
}

void LightTracer::trace(Sampler& s, LightSubpath& sub, std::vector<Splat>& out) const {
  const int max_j = std::min(ctx_.options.max_depth, kMaxMisVertices);
  sub.n = 0;
  sub.pc_C3 = 0;
  walk_light(ctx_, line_.beam(), max_j, s, [&](int j, const LightVertex& v) {
    sub.store(j, v, camera_side_.camera_guide());
    if (j == 3)
      sub.pc_C3 = camera_side_.last_vertex_density(camera_side_.medium_vertex(sub.v[2].y, v.din), line_, sub.v[1].y);
    if (j >= 2) connect(sub.ref(), j, s, out);
    return true;
  }, camera_side_.light_guide());
}

void LightTracer::connect(const SubpathRef& sub, int j, Sampler& s, std::vector<Splat>& out) const {
  // Connect y_j to the camera: the path x_1 .. x_k = y_j .. y_1.
  const PhaseFunction& ph = ctx_.phase();
  const double n = static_cast<double>(n_), A = cam_.pixel_area();
  const JoinThinning& thin = camera_side_.thinning();
  const LightVertex& v = sub.v[j];
  CameraLink c;
  if (!link_to_camera(ctx_, cam_, v.y, &c) || !(c.T > 0)) return;
  // Russian roulette on vertices that scatter toward the camera far from the
  // phase function's peak (join_thinning.h, with the camera's end at the peak).
  double keep = 1;
  if (thin.on()) {
    keep = thin.roulette(static_cast<float>(dot(v.din, -c.d)), 1.0f, s.next_u32() * 0x1p-32);
    if (keep == 0) return;
  }
  const double p1 = ph.eval(v.din, -c.d);
  if (!(p1 > 0)) return;
  Joint jt;  // the camera (x_0) joined to y_j = x_1
  jt.pc_y = vertex_density(1.0, v.sr, c.T, c.t);
  if (j >= 3) {
    const double pd = camera_side_.camera_guide().pdf(v.cell, -c.d, -v.din, p1);
    jt.pc_y1 = vertex_density(pd, sub.v[j - 1].sr, v.T_in, v.t_in);
    jt.pc_C = sub.pc_C3;
  } else {
    // x_1 = y_2 as the camera path sees it
    jt.pc_C = camera_side_.last_vertex_density(camera_side_.medium_vertex(v.y, -c.d), line_, sub.v[1].y);
  }
  const double share = mis_path(nullptr, 0, LightEnd{&sub, j}, jt, n * A * c.cos3, camera_side_.joins()).share(0);
  const double value = keep * v.beta * p1 * c.T / (c.t * c.t * A * c.cos3 * n) * share;
  if (value > 0) out.push_back({c.pixel, false, true, value});
}

}  // namespace bs::pt
