#include "pathtracer/pathtracer_method.h"

#include <fmt/format.h>

#include <atomic>
#include <functional>
#include <beamshaft/version.h>
#include <limits>
#include <memory>

#include "core/util/error.h"
#include "core/util/interrupt.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"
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
    if (!(opt_.narrow_B_l >= 0 && std::isfinite(opt_.narrow_B_l)))
      throw InputError(fmt::format("narrow_B_l = {}: must be finite and >= 0", opt_.narrow_B_l));
  }
  std::string name() const override { return "pathtracer"; }
  bool produces_psi() const override { return false; }
  bool deterministic() const override { return false; }
  std::string version() const override { return kPathTracerVersion; }
  RunResult run(const Scene& scene, const RunSettings& settings) const override;

 private:
  struct RunTimes { double wall_before = 0, preprocess = 0, train = 0, run = 0; };  // seconds
  Image make_image(const Film& film, const Scene& scene, const RunSettings& settings, const Guides& guides,
                   const RunTimes& t) const;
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

namespace {

// How a run's passes use the light side: the join pool's size and the
// light-tracing subpaths per pass (path_mis.h n_L).
struct PassPlan {
  size_t npix = 0;
  uint64_t n_splat = 0;        // light-traced single-scattering samples per pass and beam (splat.h)
  bool use_pool = false;       // the pass's joins share a pool (join_pool.h)
  size_t pool_per_beam = 0, pool_cap = 0;  // the pool's subpaths per beam; the round's bound on it
  uint64_t n_light = 0;        // light subpaths per pass and beam for light tracing

  PassPlan(const PathTracerOptions& opt, const TracingContext& ctx, size_t beams, size_t pixels) : npix(pixels) {
    n_splat = static_cast<uint64_t>(opt.line_splats) * npix;
    // The pass's join pool (join_pool.h): one subpath per pixel and beam at
    // most, within a memory bound for many beams; with it, light tracing
    // connects the pool's subpaths to the camera instead of tracing its own.
    use_pool = opt.join_pool && opt.joins && ctx.medium_present && opt.max_depth >= 2;
    const size_t pool_len = static_cast<size_t>(opt.light_tracing ? std::min(opt.max_depth, kMaxMisVertices)
                                                                   : std::min(kMaxJoinVertices, opt.max_depth - 1));
    pool_cap = kPoolVertices / (std::max<size_t>(1, beams) * std::max<size_t>(1, pool_len));
    pool_per_beam = std::max<size_t>(
        1, std::min({npix * static_cast<size_t>(opt.light_paths), static_cast<size_t>(opt.join_pool_size), pool_cap}));
    n_light = !opt.light_tracing ? 0 : use_pool ? pool_per_beam : static_cast<uint64_t>(opt.light_paths) * npix;
  }
};

// Calls trace(p, w) for every pixel p, in blocks of 64, each block with its
// own TraceScratch; stops early (returning false) when interrupted.
template <class Trace>
bool for_each_pixel(size_t npix, bool stop_on_interrupt, Trace&& trace) {
  constexpr size_t block = 64;
  std::atomic<bool> aborted{false};
  parallel_for((npix + block - 1) / block, [&](size_t bi) {
    const auto w = std::make_unique<TraceScratch>();  // the block's worker state
    for (size_t p = bi * block; p < std::min(npix, (bi + 1) * block); ++p) {
      if (stop_on_interrupt && interrupted()) { aborted = true; return; }
      trace(bi, p, *w);
    }
  });
  return !aborted;
}

// Camera-side guide training (options.h guide_camera_passes): unguided passes
// of their own streams (pass numbers from 2^40 on), not part of the image;
// the samples in (pass, block) order, so the guide is a pure function of
// scene, options and seed.
void train_camera_guide(const TracingContext& ctx, const std::vector<BeamLine>& lines, const Camera& cam,
                        const PassPlan& plan, uint64_t seed, Guides& guides) {
  const PathTracerOptions& opt = ctx.options;
  const Integrator pre(ctx, lines, cam, plan.n_splat, plan.n_light, {}, guides.light);
  const size_t npix = plan.npix, nblocks = (npix + 63) / 64;
  std::vector<std::vector<GuideSample>> rec(nblocks * opt.guide_camera_passes);
  JoinPool tpool;
  for (int t = 0; t < opt.guide_camera_passes; ++t) {
    const uint64_t pass = (uint64_t{1} << 40) + static_cast<uint64_t>(t);
    if (plan.use_pool) pre.trace_join_pool(seed, pass, plan.pool_per_beam, opt.light_tracing, tpool);
    for_each_pixel(npix, false, [&](size_t bi, size_t p, TraceScratch& w) {
      Sampler s(seed, p, pass);
      const Ray ray = cam.generate_ray(double(p % cam.width()) + s.next(), double(p / cam.width()) + s.next());
      pre.trace(ray, s, w, plan.use_pool ? &tpool : nullptr, p, &rec[t * nblocks + bi]);
    });
  }
  std::vector<GuideSample> all;
  for (const auto& r : rec) all.insert(all.end(), r.begin(), r.end());
  guides.camera_field = GuideField::fit(std::move(all), GuideFitOptions{});
}

// The light-side work of a pass: single-scattering splats (splat.h) and light
// subpaths (light_tracer.h) per beam, as sources of chunks of splats. Built in
// place (the sources hold references into it).
class LightSide {
 public:
  using Source = std::function<void(uint64_t, uint64_t, Sampler&, std::vector<Splat>&)>;  // (pass in round, chunk, ..)
  LightSide(const TracingContext& ctx, const Camera& cam, const std::vector<BeamLine>& lines,
            const Integrator& integrator, const PassPlan& plan) {
    splatters_.reserve(lines.size());
    tracers_.reserve(lines.size());
    for (const BeamLine& l : lines) {
      const Splatter& sp = splatters_.emplace_back(ctx, cam, l, plan.n_splat);
      if (sp.chunks() > 0)
        add([&sp](uint64_t, uint64_t c, Sampler& s, std::vector<Splat>& out) { sp.run_chunk(c, s, out); }, sp.chunks());
    }
    for (size_t b = 0; b < lines.size(); ++b) {
      const LightTracer& lt = tracers_.emplace_back(ctx, cam, lines[b], integrator, plan.n_light, b);
      if (lt.chunks() == 0) continue;
      if (plan.use_pool)
        add([&lt, this](uint64_t r, uint64_t c, Sampler& s, std::vector<Splat>& out) { lt.run_pool(pools[r], c, s, out); },
            lt.chunks());
      else
        add([&lt](uint64_t, uint64_t c, Sampler& s, std::vector<Splat>& out) { lt.run_chunk(c, s, out); }, lt.chunks());
    }
  }
  LightSide(const LightSide&) = delete;
  LightSide& operator=(const LightSide&) = delete;
  std::vector<JoinPool> pools;  // the round's pools, one per pass (join_pool.h)

  // Adds the splats of the round's R passes p0 .. p0 + R - 1 to vals (pass-major, Channels::kCount per pixel):
  // jobs (pass, source, chunk), each with its own stream, applied in job order.
  void add_round(uint64_t seed, uint64_t p0, uint64_t R, size_t npix, std::vector<double>& vals) {
    if (sources_.empty()) return;
    struct Job { uint64_t r; size_t src; uint64_t chunk; };
    std::vector<Job> jobs;
    for (uint64_t r = 0; r < R; ++r)
      for (size_t i = 0; i < sources_.size(); ++i)
        for (uint64_t c = 0; c < chunks_[i]; ++c) jobs.push_back({r, i, c});
    lists_.assign(jobs.size(), {});
    parallel_for(jobs.size(), [&](size_t j) {
      const Job& job = jobs[j];
      Sampler s(seed, kSplatStream + (job.src << 40) + job.chunk, p0 + job.r);
      sources_[job.src](job.r, job.chunk, s, lists_[j]);
    });
    for (size_t j = 0; j < jobs.size(); ++j)
      for (const Splat& sp : lists_[j]) {
        double* v = &vals[(jobs[j].r * npix + sp.pixel) * Channels::kCount];
        v[0] += sp.value;
        v[sp.surface ? 2 : 1] += sp.value;
        v[sp.multiple ? 4 : 3] += sp.value;
      }
  }

 private:
  void add(Source f, uint64_t chunks) {
    sources_.push_back(std::move(f));
    chunks_.push_back(chunks);
  }
  std::vector<Splatter> splatters_;
  std::vector<LightTracer> tracers_;
  std::vector<Source> sources_;
  std::vector<uint64_t> chunks_;
  std::vector<std::vector<Splat>> lists_;
};

// Adds a round's pass values (pass-major) to the film: per pixel in pass
// order, then the image sums in pixel order.
void add_round_to_film(const std::vector<double>& vals, uint64_t R, size_t npix, Film& film) {
  parallel_for((npix + 63) / 64, [&](size_t bi) {
    for (size_t p = bi * 64; p < std::min(npix, (bi + 1) * 64); ++p)
      for (uint64_t r = 0; r < R; ++r) film.add(p, &vals[(r * npix + p) * Channels::kCount]);
  });
  for (uint64_t r = 0; r < R; ++r) {
    double sum[Channels::kCount] = {};
    for (size_t p = 0; p < npix; ++p)
      for (int k = 0; k < Channels::kCount; ++k) sum[k] += vals[(r * npix + p) * Channels::kCount + k];
    film.add_pass_sum(sum);
  }
}

// The camera paths of one round's R passes, pass values into vals; false if interrupted.
bool camera_round(const Integrator& integrator, const LightSide& light, const PassPlan& plan, const Camera& cam,
                  uint64_t seed, uint64_t p0, uint64_t R, std::vector<double>& vals) {
  return for_each_pixel(plan.npix, true, [&](size_t, size_t p, TraceScratch& w) {
    const int x = static_cast<int>(p % cam.width()), y = static_cast<int>(p / cam.width());
    for (uint64_t r = 0; r < R; ++r) {
      Sampler s(seed, p, p0 + r);
      const Ray ray = cam.generate_ray(x + s.next(), y + s.next());
      const Channels c = integrator.trace(ray, s, w, plan.use_pool ? &light.pools[r] : nullptr, p);
      double* v = &vals[(r * plan.npix + p) * Channels::kCount];
      for (int k = 0; k < Channels::kCount; ++k) v[k] = c[k];
    }
  });
}

// The passes up to the settings' count or time limit, in rounds of R passes:
// enough paths to keep every core busy, few enough to react to interrupts and
// time limits within a fraction of a second. image_now(run seconds) makes a
// checkpoint's image. Returns whether it was interrupted.
template <class ImageNow>
bool render_rounds(const Integrator& integrator, LightSide& light, const PassPlan& plan, const RunSettings& settings,
                   const PathTracerOptions& opt, const Camera& cam, double t_run, Film& film, ImageNow&& image_now) {
  const size_t npix = plan.npix;
  uint64_t target = settings.samples;
  if (target == 0) target = settings.time_limit > 0 ? std::numeric_limits<uint64_t>::max() : kDefaultPasses;
  const bool timed = settings.time_limit > 0;
  Progress progress("pathtracer", timed ? static_cast<uint64_t>(settings.time_limit * 1000) : target - std::min(target, film.passes()),
                    settings.quiet);
  double last_checkpoint = t_run;
  bool was_interrupted = false;
  uint64_t reported_ms = 0;
  std::vector<double> vals;
  while (film.passes() < target) {
    const uint64_t p0 = film.passes();
    uint64_t R = std::min<uint64_t>(target - p0, std::max<uint64_t>(1, (1u << 15) / npix));
    if (plan.use_pool) R = std::min<uint64_t>(R, std::max<uint64_t>(1, plan.pool_cap / plan.pool_per_beam));
    vals.assign(R * npix * Channels::kCount, 0.0);
    if (plan.use_pool) {  // the passes' shared light subpaths for the joins (join_pool.h)
      light.pools.resize(std::max<size_t>(light.pools.size(), R));
      parallel_for(R, [&](size_t r) {
        integrator.trace_join_pool(settings.seed, p0 + r, plan.pool_per_beam, opt.light_tracing, light.pools[r]);
      });
    }
    if (!camera_round(integrator, light, plan, cam, settings.seed, p0, R, vals) || interrupted()) {
      was_interrupted = true;
      break;
    }
    light.add_round(settings.seed, p0, R, npix, vals);
    add_round_to_film(vals, R, npix, film);
    film.set_passes(p0 + R);
    const double now = now_seconds();
    if (timed) {
      const uint64_t ms = static_cast<uint64_t>(std::min(settings.time_limit, now - t_run) * 1000);
      progress.add(ms - reported_ms);
      reported_ms = ms;
    } else {
      progress.add(R);
    }
    if (opt.checkpoint && opt.checkpoint_seconds > 0 && now - last_checkpoint >= opt.checkpoint_seconds) {
      opt.checkpoint(image_now(now - t_run));
      last_checkpoint = now;
    }
    if (timed && now - t_run >= settings.time_limit) break;
  }
  progress.finish();
  return was_interrupted;
}

}  // namespace

Image PathTracerMethod::make_image(const Film& film, const Scene& scene, const RunSettings& settings,
                                   const Guides& guides, const RunTimes& t) const {
  Image img = film.to_image();
  img.meta["scene"] = scene.effective.dump();
  img.meta["derived"] = scene.derived().dump();
  img.meta["seed"] = std::to_string(settings.seed);
  img.meta["method"] = "pathtracer";
  img.meta["pt.version"] = kPathTracerVersion;
  img.meta["code_version"] = kCodeVersion;
  img.meta["wall_time_s"] = fmt::format("{:.6f}", t.wall_before + t.preprocess + t.run);
  img.meta["preprocess_s"] = fmt::format("{:.6f}", t.preprocess);
  img.meta["samples_unit"] = "paths per pixel (passes)";
  img.meta["pt.guided"] = fmt::format("light {}, camera {}", guides.light.field ? "yes" : "no",
                                      guides.camera.field ? "yes" : "no");
  img.meta["pt.guide_cells"] = fmt::format("light {} of {}, camera {} of {} (cells with a guide of all)",
                                           guides.light_field.guided_leaves(), guides.light_field.leaves(),
                                           guides.camera_field.guided_leaves(), guides.camera_field.leaves());
  img.meta["pt.guide_train_s"] = fmt::format("{:.6f}", t.train);
  for (const auto& [k, v] : option_meta()) img.meta[k] = v;
  return img;
}

RunResult PathTracerMethod::run(const Scene& scene, const RunSettings& settings) const {
  const Camera& cam = scene.require_camera();
  const double t_start = now_seconds();
  Film film(cam.width(), cam.height());
  RunTimes times;
  if (settings.resume) {
    check_resume(*settings.resume, scene, settings.seed, option_meta());
    film.load(*settings.resume);
    const auto it = settings.resume->meta.find("wall_time_s");
    if (it != settings.resume->meta.end()) times.wall_before = std::stod(it->second);
  }
  const Geometry geometry = scene.make_geometry();
  const TracingContext ctx(scene, geometry, opt_);
  std::vector<BeamLine> lines;
  lines.reserve(scene.beams.size());
  for (const BeamLight& b : scene.beams) lines.emplace_back(ctx, b);
  const PassPlan plan(opt_, ctx, lines.size(), film.pixels());
  times.preprocess = now_seconds() - t_start;
  // The guide's training is part of the estimator's work: it counts against
  // the time limit (run_seconds), and --resume repeats it (guide_train.h).
  const double t_run = now_seconds();
  Guides guides;
  train_guides(ctx, lines, cam, settings.seed, plan.npix, guides);
  if (guides.camera.field && opt_.guide_camera_passes > 0) train_camera_guide(ctx, lines, cam, plan, settings.seed, guides);
  times.train = now_seconds() - t_run;
  const Integrator integrator(ctx, lines, cam, plan.n_splat, plan.n_light, guides.camera, guides.light);
  LightSide light(ctx, cam, lines, integrator, plan);
  const auto image_now = [&](double run_seconds) {
    times.run = run_seconds;
    return make_image(film, scene, settings, guides, times);
  };
  const bool stopped = render_rounds(integrator, light, plan, settings, opt_, cam, t_run, film, image_now);
  RunResult res;
  res.run_seconds = now_seconds() - t_run;
  res.preprocess_seconds = times.preprocess;
  res.samples_done = film.passes();
  res.interrupted = stopped;
  res.out = image_now(res.run_seconds);
  return res;
}

std::unique_ptr<Method> make_pathtracer_method(const PathTracerOptions& options) {
  return std::make_unique<PathTracerMethod>(options);
}

}  // namespace bs::pt
