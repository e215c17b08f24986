// Benchmark of the path tracer (not a test: it measures, it does not judge).
// On the paper-like scene (sigma_t = 1, albedo 0.95, Gaussian phase, beam
// seen from the side) at 320 x 240 it reports, for a fixed wall time per run:
//   paths/s       camera paths per second (threads as given, default 2),
//   rel. var.     relative variance of the image's channel "medium":
//                 sum_p var_p / sum_p ref_p^2, var_p the variance of the mean,
//                 ref the full estimator's image (the same for every row),
//   efficiency    1 / (rel. var. x seconds), and its ratio to the baseline
//                 (distance sampling with next-event estimation, "dist").
// Rows: dist (baseline), dist+eq, dist+eq+bp+line (the last-vertex strategies
// for every beam), then with light tracing (lt) and joins (join) of light
// subpaths (path_mis.h), full (all six for every beam) and auto (the default:
// bp and line only for beams with B_l < 1e-3). Then auto and the
// baseline over B_l = 0.05 ... 1e-5: relative noise sqrt(rel. var.) at the
// same fixed time.
// Output: Markdown tables on stdout (and --csv FILE).
//
// --guiding: instead, the side-by-side of auto (join_pool.h's shared
// subpaths, join_thinning.h's roulette, light guiding where guide_train.cpp
// says it pays; its training inside the same wall time) and auto with
// join_resample.h's resampled joins at 160 x 120 unless --width/--height say
// otherwise, on the scene and on its variants albedo 0.5, 0.8 and phase
// B = 0.005, 0.2; --ablation adds, on the scene as given, pt-2's auto, camera
// guiding and more candidates. Each configuration runs twice for half the
// time (seeds 1 and 2, in the order A B .. B A, so that a load drifting
// during a row weighs on all alike), the two runs pooled. Per configuration: passes, wall and CPU
// seconds, the per-pixel noise floor of "medium" sqrt(sum var) / sqrt(sum
// mean^2), and the image sum with its standard error from the per-pass sums
// (film.h; the sums must agree within their errors). On a loaded machine
// compare the ratios, not absolute figures; "floor x sqrt(CPU s)" also
// corrects for the CPU time each run actually got. --tail-depth D [--tail F]:
// the second configuration is auto with the camera walk's tail roulette
// (options.h rr_tail_depth / rr_tail) instead of resampled joins.
// --join-range R: the second configuration is auto with join_thinning.h's
// distance factor beyond R mean free paths (options.h join_range; 0 = off).
// --vs-pt2: the second configuration is pt-2's auto (issue 15's baseline).
//
//   bench_pathtracer [--scene scenes/paper_like.json] [--time 20] [--threads 2] [--guiding [--ablation] [--as-given] [--tail-depth D --tail F] [--join-range R] [--vs-pt2]]
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>

#include "core/util/parallel.h"
#include "core/scene/scene.h"
#include "pathtracer/pathtracer_method.h"

using namespace bs;

namespace {

struct Row {
  std::string name;
  double B_l = 0, paths_per_s = 0, rel_var = 0, seconds = 0;
  uint64_t passes = 0;
  double sum_rse[3] = {0, 0, 0};  // relative se of the image sum: medium, single, multiple
  double efficiency() const { return 1.0 / (rel_var * seconds); }
};

Row run(const Scene& sc, const std::string& strategies, double seconds, const std::vector<float>* ref) {
  pt::PathTracerOptions o;
  pt::set_strategies(o, strategies);
  RunSettings rs;
  rs.seed = 1;
  rs.time_limit = seconds;
  rs.quiet = true;
  const RunResult r = pt::make_pathtracer_method(o)->run(sc, rs);
  const auto& m = r.out.channel("medium");
  const auto& v = r.out.channel("medium.var");
  const auto& base = ref ? *ref : m;
  double sv = 0, sm = 0;
  for (size_t i = 0; i < m.size(); ++i) sv += v[i], sm += static_cast<double>(base[i]) * base[i];
  Row row;
  row.name = strategies;
  row.B_l = sc.beams[0].B_l();
  row.passes = r.samples_done;
  row.seconds = r.run_seconds;
  row.paths_per_s = static_cast<double>(r.samples_done) * m.size() / r.run_seconds;
  row.rel_var = sv / sm;
  const char* chs[3] = {"medium", "single", "multiple"};
  for (int k = 0; k < 3; ++k) {
    double a = 0, b = 0;
    for (size_t i = 0; i < m.size(); ++i) a += r.out.channel(chs[k])[i], b += r.out.channel(std::string(chs[k]) + ".var")[i];
    row.sum_rse[k] = a > 0 ? std::sqrt(b) / a : 0.0;
  }
  return row;
}

// One configuration's runs, pooled: the pass-weighted mean of independent
// runs (other seeds), per pixel and for the image sum.
struct SideBySide {
  uint64_t passes = 0;
  double sum = 0, se2 = 0, seconds = 0, train = 0;
  double cpu = 0;  // process CPU seconds (all threads): what the runs got of a shared machine
  std::vector<double> mean, var;  // medium, per pixel
  void add(uint64_t n, const std::vector<float>& m, const std::vector<float>& v, double s, double se) {
    const double a = double(passes) / double(passes + n), b = double(n) / double(passes + n);
    if (mean.empty()) mean.assign(m.size(), 0.0), var.assign(m.size(), 0.0);
    for (size_t i = 0; i < m.size(); ++i) mean[i] = a * mean[i] + b * m[i], var[i] = a * a * var[i] + b * b * v[i];
    sum = a * sum + b * s;
    se2 = a * a * se2 + b * b * se * se;
    passes += n;
  }
  double floor() const {
    double sv = 0, sm2 = 0;
    for (size_t i = 0; i < mean.size(); ++i) sv += var[i], sm2 += mean[i] * mean[i];
    return std::sqrt(sv) / std::sqrt(sm2);
  }
  double se() const { return std::sqrt(se2); }
};

// A configuration of the side-by-side: auto with some of the new parts.
struct Config {
  std::string name;
  pt::PathTracerOptions o;
};
Config auto_with(std::string name, const std::function<void(pt::PathTracerOptions&)>& parts = {}) {
  Config c{std::move(name), {}};
  pt::set_strategies(c.o, "auto");
  if (parts) parts(c.o);
  return c;
}

void run_config(const Scene& sc, const Config& c, double seconds, uint64_t seed, SideBySide& out) {
  RunSettings rs;
  rs.seed = seed;
  rs.time_limit = seconds;
  rs.quiet = true;
  const std::clock_t c0 = std::clock();
  const RunResult r = pt::make_pathtracer_method(c.o)->run(sc, rs);
  out.cpu += double(std::clock() - c0) / CLOCKS_PER_SEC;
  // The image sum's own standard error (film.h: it counts the pixels' correlation).
  double sum = 0, se = 0;
  std::sscanf(r.out.meta.at("pt.image_sum.medium").c_str(), "%lf %lf", &sum, &se);
  out.add(r.samples_done, r.out.channel("medium"), r.out.channel("medium.var"), sum, se);
  out.seconds += r.preprocess_seconds + r.run_seconds;
  out.train += std::stod(r.out.meta.at("pt.guide_train_s"));
}

// pt-2's auto (the estimator issue 15 was measured with): no shared pool, no
// join thinning or distance roulette, no light guide, no resampled joins.
Config pt2_auto() {
  using O = pt::PathTracerOptions;
  return auto_with("pt-2 auto", [](O& o) {
    o.join_pool = false;
    o.join_thinning = 0;
    o.join_range = 0;
    o.guide_light = O::Guiding::Off;
    o.join_candidates = 0;
  });
}

void guiding_table(const std::function<Scene(const std::vector<std::string>&)>& scene, double seconds, bool ablation,
                   bool as_given, int tail_depth, double tail, double join_range, bool vs_pt2) {
  using O = pt::PathTracerOptions;
  // Today's auto against auto with resampled joins (join_resample.h: 2 joins
  // per beam drawn from 4 candidate subpaths' vertices).
  std::vector<Config> configs = {auto_with("auto"),
                                 auto_with("auto+resampled joins (4)", [](O& o) { o.join_candidates = 4; })};
  if (tail_depth > 0)  // --tail: auto against auto with the camera walk's tail roulette instead
    configs[1] = auto_with(fmt::format("auto+tail roulette ({}, {:g})", tail_depth, tail), [&](O& o) {
      o.rr_tail_depth = tail_depth;
      o.rr_tail = tail;
    });
  if (join_range >= 0)  // --join-range: auto against auto with this distance roulette (0: off, pt-4's joins)
    configs[1] = auto_with(fmt::format("auto+join range {:g}", join_range), [&](O& o) { o.join_range = join_range; });
  if (vs_pt2) configs[1] = pt2_auto();  // --vs-pt2: today's auto against the auto of issue 15's measurement
  if (ablation) {
    configs.push_back(pt2_auto());
    configs.push_back(auto_with("auto+cguide", [](O& o) { o.guide_camera = O::Guiding::On; }));
    configs.push_back(auto_with("auto+cguide from 2 camera passes", [](O& o) {
      o.guide_camera = O::Guiding::On;
      o.guide_camera_passes = 2;
    }));
    configs.push_back(auto_with("auto+resampled joins (8)", [](O& o) { o.join_candidates = 8; }));
    configs.push_back(auto_with("auto+resampled joins (16)", [](O& o) { o.join_candidates = 16; }));
  }
  fmt::print("| scene | estimator | passes | wall s (training) | CPU s | floor | sum +- se | floor vs auto | "
             "floor x sqrt(CPU s) vs auto | sum vs auto (se) |\n|---|---|---|---|---|---|---|---|---|---|\n");
  const std::vector<std::pair<std::string, std::vector<std::string>>> variants = {
      {"as given", {}},
      {"albedo 0.5", {"medium.albedo=0.5"}},
      {"albedo 0.8", {"medium.albedo=0.8"}},
      {"B 0.005", {"phase.B=0.005"}},
      {"B 0.2", {"phase.B=0.2"}}};
  for (size_t vi = 0; vi < (as_given ? 1 : variants.size()); ++vi) {
    const std::string& name = variants[vi].first;
    const Scene sc = scene(variants[vi].second);
    // The ablation's rows (configs 2 ...) on the scene as given only. Each
    // configuration runs twice for half the time, in the order 0 1 .. n n .. 1 0
    // (seeds 1, then 2), so that a load that drifts during the row weighs on
    // every configuration alike; the two halves are pooled.
    const size_t n = vi == 0 ? configs.size() : 2;
    std::vector<SideBySide> res(n);
    for (size_t k = 0; k < 2 * n; ++k) {
      const size_t ci = k < n ? k : 2 * n - 1 - k;
      run_config(sc, configs[ci], seconds / 2, k < n ? 1 : 2, res[ci]);
    }
    const SideBySide& base = res[0];
    for (size_t ci = 0; ci < n; ++ci) {
      const SideBySide& r = res[ci];
      fmt::print("| {} | {} | {} | {:.1f} ({:.1f}) | {:.0f} | {:.3g} | {:.5g} +- {:.2g} | {:.2f}x | {:.2f}x | {:.2f} |\n",
                 name, configs[ci].name, r.passes, r.seconds, r.train, r.cpu, r.floor(), r.sum, r.se(),
                 base.floor() / r.floor(), base.floor() * std::sqrt(base.cpu) / (r.floor() * std::sqrt(r.cpu)),
                 std::abs(r.sum - base.sum) / std::sqrt(r.se2 + base.se2));
      std::fflush(stdout);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Path tracer benchmark: efficiency of the full estimator against distance sampling + NEE");
  std::string scene_path = std::string(BS_SOURCE_DIR) + "/scenes/paper_like.json", csv;
  double seconds = 20;
  int threads = 2, width = 320, height = 240;
  app.add_option("--scene", scene_path)->capture_default_str();
  app.add_option("--time", seconds, "Wall time per run, seconds")->capture_default_str();
  app.add_option("--threads", threads)->capture_default_str();
  app.add_option("--width", width)->capture_default_str();
  app.add_option("--height", height)->capture_default_str();
  app.add_option("--csv", csv, "Also write the rows as CSV");
  bool sweep_only = false, guiding = false, ablation = false;
  app.add_flag("--sweep-only", sweep_only, "Only the B_l sweep");
  app.add_flag("--guiding", guiding, "Only the side-by-side of auto and auto with resampled joins (160x120 by default)");
  app.add_flag("--ablation", ablation, "With --guiding: also the new parts one at a time");
  bool as_given = false;
  app.add_flag("--as-given", as_given, "With --guiding: the scene as given only, not its variants");
  int tail_depth = 0;
  double tail = 0.5;
  app.add_option("--tail-depth", tail_depth,
                 "With --guiding: compare auto with auto + the camera walk's tail roulette from this depth on "
                 "(options.h rr_tail_depth) instead of resampled joins");
  app.add_option("--tail", tail, "With --tail-depth: the tail's survival factor")->capture_default_str();
  double join_range = -1;  // not given
  app.add_option("--join-range", join_range,
                 "With --guiding: compare auto with auto whose joins' distance roulette starts at this many mean free "
                 "paths (options.h join_range; 0 = off) instead of resampled joins");
  bool vs_pt2 = false;
  app.add_flag("--vs-pt2", vs_pt2,
               "With --guiding: compare auto with pt-2's auto (no pool, thinning, distance roulette, light guide or "
               "resampled joins: the estimator issue 15 was measured with) instead of resampled joins");
  CLI11_PARSE(app, argc, argv);
  if (guiding) {
    if (app.count("--width") == 0) width = 160;
    if (app.count("--height") == 0) height = 120;
    ThreadLimit limit(threads);
    fmt::print("scene {} at {}x{}, {} threads, {} s per run (training included)\n\n", scene_path, width, height,
               threads, seconds);
    guiding_table([&](const std::vector<std::string>& extra) {
      std::vector<std::string> sets = {fmt::format("camera.width={}", width), fmt::format("camera.height={}", height)};
      sets.insert(sets.end(), extra.begin(), extra.end());
      return load_scene(scene_path, sets);
    }, seconds, ablation, as_given, tail_depth, tail, join_range, vs_pt2);
    return 0;
  }
  ThreadLimit limit(threads);
  auto scene = [&](double B_l) {
    std::vector<std::string> sets = {fmt::format("camera.width={}", width), fmt::format("camera.height={}", height)};
    if (B_l > 0) sets.push_back(fmt::format("beams.0.B_l={}", B_l));
    return load_scene(scene_path, sets);
  };
  std::vector<Row> rows;
  const Scene sc = scene(0);
  fmt::print("scene {} at {}x{}, B_l = {}, {} threads, {} s per run\n\n", scene_path, width, height, sc.beams[0].B_l(),
             threads, seconds);
  if (!sweep_only) {
    // The reference image: the default estimator, twice as long.
    pt::PathTracerOptions full;
    pt::set_strategies(full, "auto");
    RunSettings rs;
    rs.seed = 99;
    rs.time_limit = 2 * seconds;
    rs.quiet = true;
    const Image ref_img = pt::make_pathtracer_method(full)->run(sc, rs).out;
    const std::vector<float> ref = ref_img.channel("medium");

    fmt::print("| estimator | paths/s | passes | rel. variance | time (s) | efficiency 1/(relvar s) | vs baseline |\n");
    fmt::print("|---|---|---|---|---|---|---|\n");
    double base_eff = 0;
    for (const std::string st :
         {"dist", "dist+eq", "dist+eq+bp+line", "dist+eq+lt", "dist+eq+join", "dist+eq+lt+join", "full", "auto"}) {
      Row r = run(sc, st, seconds, &ref);
      if (st == "dist") base_eff = r.efficiency();
      fmt::print("| {} | {:.0f} | {} | {:.3g} | {:.1f} | {:.3g} | {:.1f}x |\n", st == "dist" ? "baseline (dist)" : st,
                 r.paths_per_s, r.passes, r.rel_var, r.seconds, r.efficiency(), r.efficiency() / base_eff);
      rows.push_back(r);
    }
  }
  fmt::print("\nRelative standard error of the image sum (all pixels) after {} s, per channel\n"
             "(a per-pixel measure saturates at 1 when single samples dominate pixels):\n\n", seconds);
  fmt::print("| B_l | auto: medium | auto: single | auto: multiple | auto: paths/s | baseline: medium | baseline: single | "
             "baseline: multiple | baseline: paths/s |\n|---|---|---|---|---|---|---|---|---|\n");
  for (double B_l : {0.05, 5e-3, 5e-4, 5e-5, 1e-5}) {
    const Scene s = scene(B_l);
    Row f = run(s, "auto", seconds, nullptr), b = run(s, "dist", seconds, nullptr);
    fmt::print("| {:g} | {:.3g} | {:.3g} | {:.3g} | {:.0f} | {:.3g} | {:.3g} | {:.3g} | {:.0f} |\n", B_l, f.sum_rse[0],
               f.sum_rse[1], f.sum_rse[2], f.paths_per_s, b.sum_rse[0], b.sum_rse[1], b.sum_rse[2], b.paths_per_s);
    std::fflush(stdout);
    rows.push_back(f);
    rows.push_back(b);
  }
  if (!csv.empty()) {
    std::ofstream o(csv);
    o << "strategies,B_l,paths_per_s,passes,rel_var,seconds,efficiency\n";
    for (const Row& r : rows)
      o << fmt::format("{},{},{},{},{},{},{}\n", r.name, r.B_l, r.paths_per_s, r.passes, r.rel_var, r.seconds,
                       r.efficiency());
  }
  return 0;
}
