// Training of the camera walk's guide (guide_field.h): light subpaths of
// their own random streams, traced before the passes, their scattered
// vertices binned by the kd-tree and fitted per leaf. The subpaths are
// unguided, so one round of training sees the true radiance and nothing is
// iterated; the guide is a pure function of (scene, options, seed), which is
// what lets --resume rebuild it exactly instead of storing it.
#include "pathtracer/guide_train.h"

#include "core/util/parallel.h"
#include "pathtracer/light_walk.h"

namespace bs::pt {

namespace {
constexpr uint64_t kGuideStream = 3ull << 61;  // apart from pixels (< 2^32) and light tracing (1 << 62)
constexpr uint64_t kImportanceStream = 7ull << 60;  // the camera walks of the light guide
constexpr uint64_t kChunk = 1024;

template <class Job>
std::vector<GuideSample> collect(size_t jobs, Job&& job) {
  std::vector<std::vector<GuideSample>> out(jobs);
  parallel_for(jobs, [&](size_t j) { job(j, out[j]); });
  size_t n = 0;
  for (const auto& v : out) n += v.size();
  std::vector<GuideSample> all;
  all.reserve(n);
  for (const auto& v : out) all.insert(all.end(), v.begin(), v.end());  // in job order
  return all;
}
GuideSample sample_at(const Vec3& x, const Vec3& d, double w) {
  return {{float(x.x), float(x.y), float(x.z)}, {float(d.x), float(d.y), float(d.z)}, float(w)};
}
}  // namespace

std::vector<GuideSample> collect_guide_samples(const TracingContext& ctx, const std::vector<BeamLine>& lines,
                                               uint64_t seed, uint64_t paths_per_beam) {
  const int max_events = std::min(ctx.options.max_depth, kMaxMisVertices);
  if (!ctx.medium_present || max_events < 2) return {};
  const uint64_t chunks = (paths_per_beam + kChunk - 1) / kChunk;
  return collect(chunks * lines.size(), [&](size_t job, std::vector<GuideSample>& v) {
    const size_t b = job / chunks;
    const uint64_t c = job % chunks;
    Sampler s(seed, kGuideStream + (static_cast<uint64_t>(b) << 40) + c, 0);
    for (uint64_t i = c * kChunk; i < std::min(paths_per_beam, (c + 1) * kChunk); ++i)
      walk_light(ctx, lines[b].beam(), max_events, s, [&](int j, const LightVertex& lv) {
        // y_1 is the uncollided beam (the last-vertex strategies aim at it).
        if (j >= 2 && lv.sr > 0 && lv.beta > 0) v.push_back(sample_at(lv.y, -lv.din, lv.beta / lv.sr));
        return true;
      });
  });
}

std::vector<GuideSample> collect_importance_samples(const TracingContext& ctx, const Camera& cam, uint64_t seed,
                                                    uint64_t n_paths) {
  const int max_events = std::min(ctx.options.max_depth, kMaxMisVertices);
  if (!ctx.medium_present || max_events < 2) return {};
  const Medium& m = ctx.medium();
  const uint64_t npix = static_cast<uint64_t>(cam.width()) * cam.height();
  return collect((n_paths + kChunk - 1) / kChunk, [&](size_t c, std::vector<GuideSample>& v) {
    Sampler s(seed, kImportanceStream + c, 0);
    for (uint64_t i = c * kChunk; i < std::min(n_paths, (c + 1) * kChunk); ++i) {
      const uint64_t p = i % npix;
      Ray ray = cam.generate_ray(double(p % cam.width()) + s.next(), double(p / cam.width()) + s.next());
      double beta = 1;
      for (int depth = 1; depth <= max_events; ++depth) {
        const double t = m.sample_free_flight(ray, s.next());
        if (!(t < ctx.hit_distance(ray, 0.0))) break;
        const Vec3 x = ray.at(t);
        const double sr = m.sigma_t * m.rho(x);
        beta *= m.albedo();
        if (depth >= 2 && sr > 0 && beta > 0) v.push_back(sample_at(x, -ray.d, beta / sr));
        const double q = depth < ctx.options.rr_depth ? 1.0 : std::clamp(beta, 0.05, 1.0);
        if (q < 1 && s.next() >= q) break;
        beta /= q;
        const PhaseSample ps = ctx.phase().sample(-ray.d, s);
        ray = Ray{x, -ps.wo};
      }
    }
  });
}

namespace {
// A guide needs multiple scattering in the medium to learn and to serve.
bool guidable(const PathTracerOptions& opt, const TracingContext& ctx) {
  return ctx.medium_present && opt.max_depth >= 2;
}
}  // namespace

bool light_guiding_on(const PathTracerOptions& opt, const TracingContext& ctx) {
  using G = PathTracerOptions::Guiding;
  if (opt.guide_light == G::Off || !guidable(opt, ctx)) return false;
  if (opt.guide_light == G::On) return true;
  // Auto: where it was measured to pay (bench_pathtracer --guiding --ablation):
  // long forward-scattering walks, which need many scattering events to turn
  // toward the camera (the paper-like side view: albedo 0.95, mean cosine 0.9,
  // 4-5% less noise per pass). At albedo 0.8 or mean cosine 0.67 it saved
  // nothing per pass and the training cost time. The light subpaths serve
  // light tracing and the joins.
  return (opt.light_tracing || opt.joins) && ctx.medium().albedo() >= 0.9 && ctx.phase().mean_cosine() >= 0.85;
}

bool camera_guiding_on(const PathTracerOptions& opt, const TracingContext& ctx) {
  using G = PathTracerOptions::Guiding;
  if (opt.guide_camera == G::Off || !guidable(opt, ctx)) return false;
  // Auto: not anywhere yet (bench_pathtracer --guiding: it cost more than it
  // saved on every variant of the paper-like scene).
  return opt.guide_camera == G::On;
}

GuideField train_guide(const TracingContext& ctx, const std::vector<BeamLine>& lines, uint64_t seed,
                       uint64_t paths_per_beam, const GuideFitOptions& fit) {
  return GuideField::fit(collect_guide_samples(ctx, lines, seed, paths_per_beam), fit);
}

void train_guides(const TracingContext& ctx, const std::vector<BeamLine>& lines, const Camera& cam, uint64_t seed,
                  size_t pixels, Guides& out) {
  const PathTracerOptions& opt = ctx.options;
  const uint64_t n = static_cast<uint64_t>(opt.guide_paths) * pixels;
  const double kappa_p = vmf_kappa_for_mean_cosine(ctx.phase().mean_cosine());
  if (camera_guiding_on(opt, ctx)) {
    // guide_camera_passes > 0: pathtracer_method.cpp trains it from camera paths.
    if (opt.guide_camera_passes == 0) out.camera_field = train_guide(ctx, lines, seed, n, GuideFitOptions{});
    out.camera = {&out.camera_field, opt.guide_fraction, kappa_p};
  }
  if (light_guiding_on(opt, ctx)) {
    out.light_field = GuideField::fit(collect_importance_samples(ctx, cam, seed, n), GuideFitOptions{});
    out.light = {&out.light_field, opt.guide_fraction, kappa_p};
  }
}

}  // namespace bs::pt
