// Benchmark of narrowbeam/theory and narrowbeam/psi (issue 5):
//  1. pre-process time for n = 1e3 .. 1e7 axis samples: the O(n) running sums
//     (both M2 variants, and the paper's literal F1..F4 form) against the O(n^2)
//     direct quadrature of Eq. 24 (up to --max-direct-n);
//  2. the three Psi models on an N x N grid (default 200 x 200) of the scene.
// Prints CSV lines "section,what,n,seconds,extra" (stdout); timings are wall
// time of one run each on the current thread limit.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <cstdio>

#include "core/util/parallel.h"
#include "core/util/progress.h"
#include "core/scene/scene.h"
#include "psi/psi_model.h"
#include "theory/beam_params.h"

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // one CSV line at a time, also into a pipe
  CLI::App app{"bench_narrowbeam_theory: pre-process scaling and Psi model run times"};
  std::string scene_path = std::string(BS_SOURCE_DIR_BENCH) + "/scenes/paper_like.json";
  long long max_n = 10000000, max_direct_n = 30000;
  int grid = 200, threads = 0;
  std::vector<std::string> models{"proposed", "direct", "single"};
  app.add_option("--scene", scene_path, "Scene file")->capture_default_str();
  app.add_option("--max-n", max_n, "Largest n for the O(n) pre-process")->capture_default_str();
  app.add_option("--max-direct-n", max_direct_n, "Largest n for the O(n^2) reference")->capture_default_str();
  app.add_option("--grid", grid, "Psi grid side (nz = nr)")->capture_default_str();
  app.add_option("--models", models, "Psi models to time ('none': skip)")->capture_default_str();
  app.add_option("--threads", threads, "Worker threads (0 = all)");
  CLI11_PARSE(app, argc, argv);
  const bs::ThreadLimit limit(threads);
  const bs::Scene scene = bs::load_scene(scene_path);
  const auto m = bs::nb::axis_medium(scene, scene.psi.beam);
  const double L = scene.psi.z_max;
  fmt::print("section,what,n,seconds,extra\n");
  for (long long n = 1000; n <= max_n; n *= 10) {
    for (const auto v : {bs::M2Variant::Paper, bs::M2Variant::FermiEyges}) {
      const double t0 = bs::now_seconds();
      const auto bp = bs::nb::compute_beam_params(m, static_cast<int>(n), L, v, 1e-4);
      const double t = bs::now_seconds() - t0;
      fmt::print("preprocess,O(n) {},{},{:.6f},ns_per_sample={:.1f} M2(L)={:.12g}\n", bs::to_string(v), n, t,
                 1e9 * t / n, bp.M2.back());
    }
    {
      const double t0 = bs::now_seconds();
      const auto M2 = bs::nb::M2_running_F(m, static_cast<int>(n), L);
      const double t = bs::now_seconds() - t0;
      fmt::print("preprocess,O(n) literal F1..F4,{},{:.6f},M2(L)={:.12g}\n", n, t, M2.back());
    }
    for (long long nd : {n, 3 * n}) {
      if (nd > max_direct_n || (nd == 3 * n && 3 * n > max_direct_n)) continue;
      std::vector<double> z(nd + 1);
      for (long long i = 0; i <= nd; ++i) z[i] = L * static_cast<double>(i) / static_cast<double>(nd);
      for (const auto v : {bs::M2Variant::Paper, bs::M2Variant::FermiEyges}) {
        const double t0 = bs::now_seconds();
        const auto M2 = bs::nb::M2_direct(m, z, v);
        const double t = bs::now_seconds() - t0;
        fmt::print("preprocess,O(n^2) {},{},{:.6f},M2(L)={:.12g}\n", bs::to_string(v), nd, t, M2.back());
      }
    }
  }
  bs::Scene s = scene;
  s.psi.nz = grid;
  s.psi.nr = grid;
  for (const auto& name : models) {
    if (name == "none") continue;
    bs::RunSettings rs;
    rs.quiet = true;
    const auto r = bs::nb::make_psi_method(name)->run(s, rs);
    fmt::print("psi,{},{}x{},{:.6f},preprocess_s={:.6f}\n", name, grid, grid, r.run_seconds + r.preprocess_seconds,
               r.preprocess_seconds);
  }
  return 0;
}
