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
// --guiding: instead, the side-by-side of pt-2's auto (one join subpath per
// camera path, no guiding) and today's (the joins' shared pool of
// join_pool.h, light guiding where guide_train.h says it pays; its training
// inside the same wall time) at 160 x 120 unless --width/--height say
// otherwise, on the scene and on its variants albedo 0.5, 0.8 and phase
// B = 0.005, 0.2; --ablation adds the new parts one at a time. Per run:
// passes, the per-pixel noise floor of "medium" sqrt(sum var) / sqrt(sum
// mean^2) (each run's own image), and the image sum with its standard error
// from the per-pass sums (film.h; the sums must agree within their errors).
// The runs go one after the other, so on a loaded machine compare the ratio,
// not absolute figures.
//
//   bench_pathtracer [--scene scenes/paper_like.json] [--time 20] [--threads 2] [--guiding [--ablation]]
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <functional>

#include "core/parallel.h"
#include "core/scene.h"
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

struct SideBySide {
  uint64_t passes = 0;
  double floor = 0, sum = 0, se = 0, seconds = 0, train = 0;
};

// A configuration of the side-by-side: auto with some of the new parts.
struct Config {
  std::string name;
  bool pool = true;
  pt::PathTracerOptions::Guiding light = pt::PathTracerOptions::Guiding::Auto, camera = pt::PathTracerOptions::Guiding::Off;
};

SideBySide run_config(const Scene& sc, const Config& c, double seconds) {
  pt::PathTracerOptions o;
  pt::set_strategies(o, "auto");
  o.join_pool = c.pool;
  o.guide_light = c.light;
  o.guide_camera = c.camera;
  RunSettings rs;
  rs.seed = 1;
  rs.time_limit = seconds;
  rs.quiet = true;
  const RunResult r = pt::make_pathtracer_method(o)->run(sc, rs);
  const auto& m = r.out.channel("medium");
  const auto& v = r.out.channel("medium.var");
  SideBySide out;
  double sv = 0, sm2 = 0;
  for (size_t i = 0; i < m.size(); ++i) sv += v[i], sm2 += double(m[i]) * m[i];
  out.passes = r.samples_done;
  out.floor = std::sqrt(sv) / std::sqrt(sm2);
  // The image sum's own standard error (film.h: it counts the pixels' correlation).
  std::sscanf(r.out.meta.at("pt.image_sum.medium").c_str(), "%lf %lf", &out.sum, &out.se);
  out.seconds = r.preprocess_seconds + r.run_seconds;
  out.train = std::stod(r.out.meta.at("pt.guide_train_s"));
  return out;
}

void guiding_table(const std::function<Scene(const std::vector<std::string>&)>& scene, double seconds, bool ablation) {
  using G = pt::PathTracerOptions::Guiding;
  std::vector<Config> configs = {{"pt-2 auto", false, G::Off, G::Off}, {"auto", true, G::Auto, G::Off}};
  if (ablation) {
    configs.push_back({"pool only", true, G::Off, G::Off});
    configs.push_back({"lguide only", false, G::On, G::Off});
    configs.push_back({"pool+cguide", true, G::Off, G::On});
    configs.push_back({"pool+lguide+cguide", true, G::On, G::On});
  }
  fmt::print("| scene | estimator | passes | wall s (training) | floor | sum +- se | floor vs pt-2 | sum vs pt-2 (se) |\n"
             "|---|---|---|---|---|---|---|---|\n");
  const std::vector<std::pair<std::string, std::vector<std::string>>> variants = {
      {"as given", {}},
      {"albedo 0.5", {"medium.albedo=0.5"}},
      {"albedo 0.8", {"medium.albedo=0.8"}},
      {"B 0.005", {"phase.B=0.005"}},
      {"B 0.2", {"phase.B=0.2"}}};
  for (const auto& [name, sets] : variants) {
    const Scene sc = scene(sets);
    SideBySide base;
    for (const Config& c : configs) {
      const SideBySide r = run_config(sc, c, seconds);
      if (&c == &configs[0]) base = r;
      fmt::print("| {} | {} | {} | {:.1f} ({:.1f}) | {:.3g} | {:.5g} +- {:.2g} | {:.2f}x | {:.2f} |\n", name, c.name,
                 r.passes, r.seconds, r.train, r.floor, r.sum, r.se, base.floor / r.floor,
                 std::abs(r.sum - base.sum) / std::sqrt(r.se * r.se + base.se * base.se));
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
  app.add_flag("--guiding", guiding, "Only the side-by-side of pt-2's auto and today's (160x120 by default)");
  app.add_flag("--ablation", ablation, "With --guiding: also the new parts one at a time");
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
    }, seconds, ablation);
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
