#include "pathtracer/pathtracer_method.h"

#include <fmt/format.h>

#include <atomic>
#include <functional>
#include <beamshaft/version.h>
#include <limits>
#include <memory>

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
// Light-subpath vertices the join pools of a round may hold at most (about
// 160 bytes each), counting every subpath at its longest.
constexpr size_t kPoolVertices = size_t{1} << 20;

class PathTracerMethod final : public Method {
 public:
  explicit PathTracerMethod(PathTracerOptions o) : opt_(std::move(o)) {
    if (opt_.max_depth < 1) throw InputError(fmt::format("max_depth = {}: must be >= 1", opt_.max_depth));
    if (opt_.rr_depth < 0) throw InputError(fmt::format("rr_depth = {}: must be >= 0", opt_.rr_depth));
    if (opt_.rr_tail_depth < 0)
      throw InputError(fmt::format("rr_tail_depth = {}: must be >= 0 (0 = off)", opt_.rr_tail_depth));
    if (!(opt_.rr_tail > 0 && opt_.rr_tail <= 1))
      throw InputError(fmt::format("rr_tail = {}: must be in (0, 1]", opt_.rr_tail));
    if (opt_.line_splats < 1) throw InputError(fmt::format("line_splats = {}: must be >= 1", opt_.line_splats));
    if (opt_.light_paths < 1) throw InputError(fmt::format("light_paths = {}: must be >= 1", opt_.light_paths));
    if (!(opt_.guide_fraction > 0 && opt_.guide_fraction < 1))
      throw InputError(fmt::format("guide_fraction = {}: must be in (0, 1)", opt_.guide_fraction));
    if (opt_.guide_camera_passes < 0 || opt_.guide_camera_passes > 64)
      throw InputError(fmt::format("guide_camera_passes = {}: must be in 0 .. 64", opt_.guide_camera_passes));
    if (opt_.guide_paths < 1) throw InputError(fmt::format("guide_paths = {}: must be >= 1", opt_.guide_paths));
    if (opt_.join_pool_size < 1) throw InputError(fmt::format("join_pool_size = {}: must be >= 1", opt_.join_pool_size));
    if (opt_.join_subpaths < 1 || opt_.join_subpaths > 16)
      throw InputError(fmt::format("join_subpaths = {}: must be in 1 .. 16", opt_.join_subpaths));
    if (opt_.join_candidates < -1 || opt_.join_candidates > 16)
      throw InputError(fmt::format("join_candidates = {}: must be -1 (auto) or in 0 .. 16", opt_.join_candidates));
    if (!(opt_.join_thinning >= 0 && opt_.join_thinning < 1))
      throw InputError(fmt::format("join_thinning = {}: must be in [0, 1)", opt_.join_thinning));
    if (!(opt_.join_range >= 0 && std::isfinite(opt_.join_range)))
      throw InputError(fmt::format("join_range = {}: must be finite and >= 0", opt_.join_range));
  }
  std::string name() const override { return "pathtracer"; }
  bool produces_psi() const override { return false; }
  bool deterministic() const override { return false; }
  std::string version() const override { return kPathTracerVersion; }
  RunResult run(const Scene& scene, const RunSettings& settings) const override;

 private:
  std::map<std::string, std::string> option_meta() const {
    std::map<std::string, std::string> m = {{"pt.strategies", opt_.strategy_name()},
            {"pt.max_depth", std::to_string(opt_.max_depth)},
            {"pt.rr_depth", std::to_string(opt_.rr_depth)},
            {"pt.line_splats", std::to_string(opt_.line_splats)},
            {"pt.light_paths", std::to_string(opt_.light_tracing ? opt_.light_paths : 0)},
            {"pt.guiding", fmt::format("light {}, camera {} (fraction {:g}, {} training paths per pixel)",
                                       guiding_name(opt_.guide_light), guiding_name(opt_.guide_camera),
                                       opt_.guide_fraction, opt_.guide_paths)},
            {"pt.join_pool", opt_.join_pool ? fmt::format("shared, {} per camera vertex and beam", opt_.join_subpaths)
                                            : std::string("per path")},
            {"pt.join_thinning", fmt::format("{:g}", opt_.join_thinning)}};
    // Only when on: auto (off everywhere so far) and 0 make pt-4's images,
    // whose files keep resuming.
    if (opt_.join_range > 0) m["pt.join_range"] = fmt::format("{:g}", opt_.join_range);
    if (opt_.join_candidates > 0) m["pt.join_candidates"] = std::to_string(opt_.join_candidates);
    if (opt_.guide_camera_passes > 0) m["pt.guide_camera_passes"] = std::to_string(opt_.guide_camera_passes);
    if (opt_.rr_tail_depth > 0) m["pt.rr_tail"] = fmt::format("from {} events on, x {:g}", opt_.rr_tail_depth, opt_.rr_tail);
    return m;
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
  // The pass's join pool (join_pool.h): one subpath per pixel and beam at
  // most, within a memory bound for many beams; with it, light tracing
  // connects the pool's subpaths to the camera instead of tracing its own.
  const bool use_pool = opt_.join_pool && opt_.joins && ctx.medium_present && opt_.max_depth >= 2;
  const size_t pool_len = static_cast<size_t>(opt_.light_tracing ? std::min(opt_.max_depth, kMaxMisVertices)
                                                                  : std::min(kMaxJoinVertices, opt_.max_depth - 1));
  const size_t pool_cap = kPoolVertices / (std::max<size_t>(1, lines.size()) * std::max<size_t>(1, pool_len));
  const size_t pool_per_beam = std::max<size_t>(
      1, std::min({npix * static_cast<size_t>(opt_.light_paths), static_cast<size_t>(opt_.join_pool_size), pool_cap}));
  const uint64_t n_light = !opt_.light_tracing ? 0 : use_pool ? pool_per_beam : static_cast<uint64_t>(opt_.light_paths) * npix;
  const double preprocess = now_seconds() - t_start;
  // The guide's training is part of the estimator's work: it counts against
  // the time limit (run_seconds), and --resume repeats it (guide_train.h).
  const double t_run = now_seconds();
  Guides guides;
  train_guides(ctx, lines, cam, settings.seed, npix, guides);
  if (guides.camera.field && opt_.guide_camera_passes > 0) {
    // Camera-side training (options.h guide_camera_passes): unguided passes of
    // their own streams (pass numbers from 2^40 on), not part of the image;
    // the samples in (pass, block) order, so the guide is a pure function of
    // scene, options and seed.
    const Integrator pre(ctx, lines, cam, n_splat, n_light, {}, guides.light);
    const size_t block = 64, nblocks = (npix + block - 1) / block;
    std::vector<std::vector<GuideSample>> rec(nblocks * opt_.guide_camera_passes);
    JoinPool tpool;
    for (int t = 0; t < opt_.guide_camera_passes; ++t) {
      const uint64_t pass = (uint64_t{1} << 40) + static_cast<uint64_t>(t);
      if (use_pool) pre.trace_join_pool(settings.seed, pass, pool_per_beam, opt_.light_tracing, tpool);
      parallel_for(nblocks, [&](size_t bi) {
        const auto w = std::make_unique<TraceScratch>();  // the block's worker state
        for (size_t p = bi * block; p < std::min(npix, (bi + 1) * block); ++p) {
          Sampler s(settings.seed, p, pass);
          const Ray ray = cam.generate_ray(double(p % cam.width()) + s.next(), double(p / cam.width()) + s.next());
          pre.trace(ray, s, *w, use_pool ? &tpool : nullptr, p, &rec[t * nblocks + bi]);
        }
      });
    }
    std::vector<GuideSample> all;
    for (const auto& r : rec) all.insert(all.end(), r.begin(), r.end());
    guides.camera_field = GuideField::fit(std::move(all), GuideFitOptions{});
  }
  const double train_seconds = now_seconds() - t_run;
  const Integrator integrator(ctx, lines, cam, n_splat, n_light, guides.camera, guides.light);
  // Light-side work of a pass: single-scattering splats and light subpaths, per beam.
  // (r: the pass in the round, for the pool.)
  std::vector<JoinPool> pools;
  std::vector<std::function<void(uint64_t, uint64_t, Sampler&, std::vector<Splat>&)>> sources;
  std::vector<uint64_t> source_chunks;
  std::vector<Splatter> splatters;
  std::vector<LightTracer> tracers;
  splatters.reserve(lines.size());
  tracers.reserve(lines.size());
  for (const BeamLine& l : lines) {
    const Splatter& sp = splatters.emplace_back(ctx, cam, l, n_splat);
    if (sp.chunks() > 0) {
      sources.push_back([&sp](uint64_t, uint64_t c, Sampler& s, std::vector<Splat>& out) { sp.run_chunk(c, s, out); });
      source_chunks.push_back(sp.chunks());
    }
  }
  for (size_t b = 0; b < lines.size(); ++b) {
    const LightTracer& lt = tracers.emplace_back(ctx, cam, lines[b], integrator, n_light, b);
    if (lt.chunks() == 0) continue;
    if (use_pool)
      sources.push_back([&lt, &pools](uint64_t r, uint64_t c, Sampler& s, std::vector<Splat>& out) {
        lt.run_pool(pools[r], c, s, out);
      });
    else
      sources.push_back([&lt](uint64_t, uint64_t c, Sampler& s, std::vector<Splat>& out) { lt.run_chunk(c, s, out); });
    source_chunks.push_back(lt.chunks());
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
    img.meta["pt.guided"] = fmt::format("light {}, camera {}", guides.light.field ? "yes" : "no",
                                        guides.camera.field ? "yes" : "no");
    img.meta["pt.guide_cells"] = fmt::format("light {} of {}, camera {} of {} (cells with a guide of all)",
                                             guides.light_field.guided_leaves(), guides.light_field.leaves(),
                                             guides.camera_field.guided_leaves(), guides.camera_field.leaves());
    img.meta["pt.guide_train_s"] = fmt::format("{:.6f}", train_seconds);
    for (const auto& [k, v] : om) img.meta[k] = v;
    return img;
  };

  std::vector<double> vals;
  std::vector<std::vector<Splat>> splat_lists;
  while (film.passes() < target) {
    const uint64_t p0 = film.passes();
    // A round of R passes: enough paths to keep every core busy, few enough
    // to react to interrupts and time limits within a fraction of a second.
    uint64_t R = std::min<uint64_t>(target - p0, std::max<uint64_t>(1, (1u << 15) / npix));
    if (use_pool) R = std::min<uint64_t>(R, std::max<uint64_t>(1, pool_cap / pool_per_beam));
    vals.assign(R * npix * Channels::kCount, 0.0);
    if (use_pool) {  // the passes' shared light subpaths for the joins (join_pool.h)
      pools.resize(std::max<size_t>(pools.size(), R));
      parallel_for(R, [&](size_t r) {
        integrator.trace_join_pool(settings.seed, p0 + r, pool_per_beam, opt_.light_tracing, pools[r]);
      });
    }
    std::atomic<bool> aborted{false};
    const size_t block = 64;
    parallel_for((npix + block - 1) / block, [&](size_t bi) {
      const auto w = std::make_unique<TraceScratch>();  // the block's worker state
      for (size_t p = bi * block; p < std::min(npix, (bi + 1) * block); ++p) {
        if (interrupted()) { aborted = true; return; }
        const int x = static_cast<int>(p % cam.width()), y = static_cast<int>(p / cam.width());
        for (uint64_t r = 0; r < R; ++r) {
          Sampler s(settings.seed, p, p0 + r);
          const Ray ray = cam.generate_ray(x + s.next(), y + s.next());
          const Channels c = integrator.trace(ray, s, *w, use_pool ? &pools[r] : nullptr, p);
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
        sources[job.src](job.r, job.chunk, s, splat_lists[j]);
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
