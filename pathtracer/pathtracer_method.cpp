#include "pathtracer/pathtracer_method.h"

#include <fmt/format.h>

#include <atomic>
#include <functional>
#include <beamshaft/version.h>
#include <limits>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "pathtracer/film.h"
#include "pathtracer/guide_train.h"
#include "pathtracer/integrator.h"
#include "pathtracer/join_pool.h"
#include "pathtracer/light_tracer.h"
#include "pathtracer/splat.h"

namespace bs::pt {

namespace {

constexpr uint64_t kSplatStream = 1ull << 62;  // stream keys of light tracing, apart from pixel indices
constexpr uint64_t kDefaultPasses = 64;
constexpr size_t kPoolSubpaths = 24576;  // join subpaths held at once (about 3 KB each)

class PathTracerMethod final : public Method {
 public:
  explicit PathTracerMethod(PathTracerOptions o) : opt_(std::move(o)) {
    if (opt_.max_depth < 1) throw InputError(fmt::format("max_depth = {}: must be >= 1", opt_.max_depth));
    if (opt_.rr_depth < 0) throw InputError(fmt::format("rr_depth = {}: must be >= 0", opt_.rr_depth));
    if (opt_.line_splats < 1) throw InputError(fmt::format("line_splats = {}: must be >= 1", opt_.line_splats));
    if (opt_.light_paths < 1) throw InputError(fmt::format("light_paths = {}: must be >= 1", opt_.light_paths));
    if (!(opt_.guide_fraction > 0 && opt_.guide_fraction < 1))
      throw InputError(fmt::format("guide_fraction = {}: must be in (0, 1)", opt_.guide_fraction));
    if (opt_.guide_paths < 1) throw InputError(fmt::format("guide_paths = {}: must be >= 1", opt_.guide_paths));
  }
  std::string name() const override { return "pathtracer"; }
  bool produces_psi() const override { return false; }
  bool deterministic() const override { return false; }
  std::string version() const override { return kPathTracerVersion; }
  RunResult run(const Scene& scene, const RunSettings& settings) const override;

 private:
  std::map<std::string, std::string> option_meta() const {
    return {{"pt.strategies", opt_.strategy_name()},
            {"pt.max_depth", std::to_string(opt_.max_depth)},
            {"pt.rr_depth", std::to_string(opt_.rr_depth)},
            {"pt.line_splats", std::to_string(opt_.line_splats)},
            {"pt.light_paths", std::to_string(opt_.light_tracing ? opt_.light_paths : 0)},
            {"pt.guiding", fmt::format("light {}, camera {} (fraction {:g}, {} training paths per pixel)",
                                       guiding_name(opt_.guide_light), guiding_name(opt_.guide_camera),
                                       opt_.guide_fraction, opt_.guide_paths)},
            {"pt.join_pool", opt_.join_pool ? "shared" : "per path"}};
  }
  PathTracerOptions opt_;
};

void check_resume(const Image& img, const Scene& scene, uint64_t seed, const std::map<std::string, std::string>& om) {
  auto get = [&](const std::string& k) {
    const auto it = img.meta.find(k);
    return it == img.meta.end() ? std::string("<missing>") : it->second;
  };
  if (get("method") != "pathtracer") throw InputError(fmt::format("resume: file was made by '{}', not the pathtracer", get("method")));
  if (get("pt.version") != kPathTracerVersion)
    throw InputError(fmt::format("resume: file is from path tracer version {}, this is {}", get("pt.version"), kPathTracerVersion));
  if (get("seed") != std::to_string(seed))
    throw InputError(fmt::format("resume: file used --seed {}, this run --seed {}", get("seed"), seed));
  if (get("scene") != scene.effective.dump())
    throw InputError("resume: the file's effective scene differs from this run's (scene file or --set changed)");
  for (const auto& [k, v] : om)
    if (get(k) != v) throw InputError(fmt::format("resume: option {} was '{}', now '{}'", k, get(k), v));
}

}  // namespace

RunResult PathTracerMethod::run(const Scene& scene, const RunSettings& settings) const {
  const Camera& cam = scene.require_camera();
  const double t_start = now_seconds();
  const std::map<std::string, std::string> om = option_meta();
  Film film(cam.width(), cam.height());
  double wall_before = 0;
  if (settings.resume) {
    check_resume(*settings.resume, scene, settings.seed, om);
    film.load(*settings.resume);
    const auto it = settings.resume->meta.find("wall_time_s");
    if (it != settings.resume->meta.end()) wall_before = std::stod(it->second);
  }
  const Geometry geometry = scene.make_geometry();
  const TracingContext ctx(scene, geometry, opt_);
  std::vector<BeamLine> lines;
  lines.reserve(scene.beams.size());
  for (const BeamLight& b : scene.beams) lines.emplace_back(ctx, b);
  const size_t npix = film.pixels();
  const uint64_t n_splat = static_cast<uint64_t>(opt_.line_splats) * npix;
  const uint64_t n_light = opt_.light_tracing ? static_cast<uint64_t>(opt_.light_paths) * npix : 0;
  const double preprocess = now_seconds() - t_start;
  // The guide's training is part of the estimator's work: it counts against
  // the time limit (run_seconds), and --resume repeats it (guide_train.h).
  const double t_run = now_seconds();
  const bool guide_camera = camera_guiding_on(opt_, ctx), guide_light = light_guiding_on(opt_, ctx);
  GuideField field, light_field;
  CameraGuide guide;
  LightGuide light_guide;
  const double kappa_p = vmf_kappa_for_mean_cosine(ctx.phase().mean_cosine());
  if (guide_camera) {
    field = train_guide(ctx, lines, settings.seed, static_cast<uint64_t>(opt_.guide_paths) * npix, GuideFitOptions{});
    guide = {&field, opt_.guide_fraction, kappa_p};
  }
  if (guide_light) {
    light_field = GuideField::fit(
        collect_importance_samples(ctx, cam, settings.seed, static_cast<uint64_t>(opt_.guide_paths) * npix),
        GuideFitOptions{});
    light_guide = {&light_field, opt_.guide_fraction, kappa_p};
  }
  const double train_seconds = now_seconds() - t_run;
  const Integrator integrator(ctx, lines, cam, n_splat, n_light, guide, light_guide);
  // Light-side work of a pass: single-scattering splats and light subpaths, per beam.
  std::vector<std::function<void(uint64_t, Sampler&, std::vector<Splat>&)>> sources;
  std::vector<uint64_t> source_chunks;
  std::vector<Splatter> splatters;
  std::vector<LightTracer> tracers;
  splatters.reserve(lines.size());
  tracers.reserve(lines.size());
  for (const BeamLine& l : lines) {
    const Splatter& sp = splatters.emplace_back(ctx, cam, l, n_splat);
    if (sp.chunks() > 0) {
      sources.push_back([&sp](uint64_t c, Sampler& s, std::vector<Splat>& out) { sp.run_chunk(c, s, out); });
      source_chunks.push_back(sp.chunks());
    }
  }
  for (const BeamLine& l : lines) {
    const LightTracer& lt = tracers.emplace_back(ctx, cam, l, integrator, n_light);
    if (lt.chunks() > 0) {
      sources.push_back([&lt](uint64_t c, Sampler& s, std::vector<Splat>& out) { lt.run_chunk(c, s, out); });
      source_chunks.push_back(lt.chunks());
    }
  }

  uint64_t target = settings.samples;
  if (target == 0) target = settings.time_limit > 0 ? std::numeric_limits<uint64_t>::max() : kDefaultPasses;
  const bool timed = settings.time_limit > 0;
  Progress progress("pathtracer", timed ? static_cast<uint64_t>(settings.time_limit * 1000) : target - std::min(target, film.passes()),
                    settings.quiet);
  double last_checkpoint = t_run;
  bool was_interrupted = false;
  uint64_t reported_ms = 0;

  auto make_image = [&](double run_seconds) {
    Image img = film.to_image();
    img.meta["scene"] = scene.effective.dump();
    img.meta["derived"] = scene.derived().dump();
    img.meta["seed"] = std::to_string(settings.seed);
    img.meta["method"] = "pathtracer";
    img.meta["pt.version"] = kPathTracerVersion;
    img.meta["code_version"] = kCodeVersion;
    img.meta["wall_time_s"] = fmt::format("{:.6f}", wall_before + preprocess + run_seconds);
    img.meta["preprocess_s"] = fmt::format("{:.6f}", preprocess);
    img.meta["samples_unit"] = "paths per pixel (passes)";
    img.meta["pt.guided"] = fmt::format("light {}, camera {}", guide_light ? "yes" : "no", guide_camera ? "yes" : "no");
    img.meta["pt.guide_cells"] = fmt::format("light {} of {}, camera {} of {} (cells with a guide of all)",
                                             light_field.guided_leaves(), light_field.leaves(), field.guided_leaves(),
                                             field.leaves());
    img.meta["pt.guide_train_s"] = fmt::format("{:.6f}", train_seconds);
    for (const auto& [k, v] : om) img.meta[k] = v;
    return img;
  };

  std::vector<double> vals;
  std::vector<std::vector<Splat>> splat_lists;
  std::vector<JoinPool> pools;
  const bool use_pool = integrator.joins() && opt_.join_pool;
  // One join subpath per pixel and beam, as many as camera paths, within a
  // memory bound for many beams.
  const size_t pool_per_beam = std::max<size_t>(1, std::min(npix, kPoolSubpaths / std::max<size_t>(1, lines.size())));
  while (film.passes() < target) {
    const uint64_t p0 = film.passes();
    // A round of R passes: enough paths to keep every core busy, few enough
    // to react to interrupts and time limits within a fraction of a second.
    uint64_t R = std::min<uint64_t>(target - p0, std::max<uint64_t>(1, (1u << 15) / npix));
    if (use_pool) R = std::min<uint64_t>(R, std::max<uint64_t>(1, kPoolSubpaths / (pool_per_beam * lines.size())));
    vals.assign(R * npix * Channels::kCount, 0.0);
    if (use_pool) {  // the passes' shared light subpaths for the joins (join_pool.h)
      pools.resize(std::max<size_t>(pools.size(), R));
      parallel_for(R, [&](size_t r) { integrator.trace_join_pool(settings.seed, p0 + r, pool_per_beam, pools[r]); });
    }
    std::atomic<bool> aborted{false};
    const size_t block = 64;
    parallel_for((npix + block - 1) / block, [&](size_t bi) {
      for (size_t p = bi * block; p < std::min(npix, (bi + 1) * block); ++p) {
        if (interrupted()) { aborted = true; return; }
        const int x = static_cast<int>(p % cam.width()), y = static_cast<int>(p / cam.width());
        for (uint64_t r = 0; r < R; ++r) {
          Sampler s(settings.seed, p, p0 + r);
          const Ray ray = cam.generate_ray(x + s.next(), y + s.next());
          const Channels c = integrator.trace(ray, s, use_pool ? &pools[r] : nullptr, p);
          double* v = &vals[(r * npix + p) * Channels::kCount];
          for (int k = 0; k < Channels::kCount; ++k) v[k] = c[k];
        }
      }
    });
    if (aborted || interrupted()) { was_interrupted = true; break; }
    if (!sources.empty()) {
      // Jobs (pass, source, chunk), each with its own stream; applied in job order.
      struct Job { uint64_t r; size_t src; uint64_t chunk; };
      std::vector<Job> jobs;
      for (uint64_t r = 0; r < R; ++r)
        for (size_t i = 0; i < sources.size(); ++i)
          for (uint64_t c = 0; c < source_chunks[i]; ++c) jobs.push_back({r, i, c});
      splat_lists.assign(jobs.size(), {});
      parallel_for(jobs.size(), [&](size_t j) {
        const Job& job = jobs[j];
        Sampler s(settings.seed, kSplatStream + (job.src << 40) + job.chunk, p0 + job.r);
        sources[job.src](job.chunk, s, splat_lists[j]);
      });
      for (size_t j = 0; j < jobs.size(); ++j)
        for (const Splat& sp : splat_lists[j]) {
          double* v = &vals[(jobs[j].r * npix + sp.pixel) * Channels::kCount];
          v[0] += sp.value;
          v[sp.surface ? 2 : 1] += sp.value;
          v[sp.multiple ? 4 : 3] += sp.value;
        }
    }
    parallel_for((npix + block - 1) / block, [&](size_t bi) {
      for (size_t p = bi * block; p < std::min(npix, (bi + 1) * block); ++p)
        for (uint64_t r = 0; r < R; ++r) film.add(p, &vals[(r * npix + p) * Channels::kCount]);
    });
    for (uint64_t r = 0; r < R; ++r) {  // the image sums, in pixel order
      double sum[Channels::kCount] = {};
      for (size_t p = 0; p < npix; ++p)
        for (int k = 0; k < Channels::kCount; ++k) sum[k] += vals[(r * npix + p) * Channels::kCount + k];
      film.add_pass_sum(sum);
    }
    film.set_passes(p0 + R);
    const double now = now_seconds();
    if (timed) {
      const uint64_t ms = static_cast<uint64_t>(std::min(settings.time_limit, now - t_run) * 1000);
      progress.add(ms - reported_ms);
      reported_ms = ms;
    } else {
      progress.add(R);
    }
    if (opt_.checkpoint && opt_.checkpoint_seconds > 0 && now - last_checkpoint >= opt_.checkpoint_seconds) {
      opt_.checkpoint(make_image(now - t_run));
      last_checkpoint = now;
    }
    if (timed && now - t_run >= settings.time_limit) break;
  }
  progress.finish();
  RunResult res;
  res.run_seconds = now_seconds() - t_run;
  res.preprocess_seconds = preprocess;
  res.samples_done = film.passes();
  res.interrupted = was_interrupted;
  res.out = make_image(res.run_seconds);
  return res;
}

std::unique_ptr<Method> make_pathtracer_method(const PathTracerOptions& options) {
  return std::make_unique<PathTracerMethod>(options);
}

}  // namespace bs::pt
