// Run time of the proposed renderer against its own accuracy (issue 6): the
// paper-like scene (sigma_t = 1, albedo 0.95, one beam) at 640 x 480; the
// paper reports 160 ms on a GeForce GTX 690, the goal here is <= 160 ms on
// 2 CPU cores at the step count whose image is within 1% of the converged one.
//   bench_narrowbeam_render [--scene FILE] [--threads 2] [--steps 4,8,16,...]
//                           [--converged 4096] [--error-width 160] [--set k=v ...]
// Error: relative L2 of the "medium" image against the same march at
// --converged steps (adaptive), measured on an --error-width wide image of the
// same camera (the per-ray error does not depend on the resolution; this keeps
// the converged reference affordable). Timing: best of --repeats full-size
// renders, the pre-process (beam parameters, tube) reported apart.
// Side by side (first, always): the vector kernel (ms_kernel.h) against the
// scalar code path of before it (make_proposed_method(false)), adaptive march
// at --compare-steps, at each of --compare-threads, old and new alternated
// --repeats times in this one process; best wall times, and the ratio new/old
// of pre-process + render. --compare-only stops after it.
// Then (issue 19, part 1) image-space refinement at --refine-blocks against
// every pixel, alternated likewise, its error on the timed image itself
// against every pixel at --refine-converged steps; --refine-only runs only it.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "core/util/parallel.h"
#include "core/scene/scene.h"
#include "render/render_methods.h"
#include "render/renderer.h"

namespace {

double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Err {
  double rel_l2 = 0, max_rel = 0;
};

Err error(const std::vector<float>& a, const std::vector<float>& ref) {
  double num = 0, den = 0, peak = 0;
  for (float v : ref) peak = std::max(peak, static_cast<double>(v));
  Err e;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = a[i] - ref[i];
    num += d * d;
    den += static_cast<double>(ref[i]) * ref[i];
    if (ref[i] > 0.01 * peak) e.max_rel = std::max(e.max_rel, std::abs(d) / ref[i]);
  }
  e.rel_l2 = den > 0 ? std::sqrt(num / den) : 0.0;
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_narrowbeam_render: run time vs accuracy of the proposed renderer"};
  std::string scene_path = std::string(BS_SOURCE_DIR) + "/scenes/paper_like.json";
  int threads = 2, repeats = 3, width = 640, height = 480, error_width = 160, converged = 4096;
  std::vector<int> steps{4, 8, 12, 16, 24, 32, 48, 64, 128};
  std::vector<std::string> sets;
  app.add_option("--scene", scene_path, "Scene file")->capture_default_str();
  app.add_option("--threads", threads, "Worker threads")->capture_default_str();
  app.add_option("--repeats", repeats, "Timed runs per row; the best is reported")->capture_default_str();
  app.add_option("--steps", steps, "Step counts to measure")->delimiter(',');
  app.add_option("--converged", converged, "Steps of the converged reference")->capture_default_str();
  app.add_option("--error-width", error_width, "Width of the image the error is measured on")->capture_default_str();
  app.add_option("--width", width, "Timed image width")->capture_default_str();
  app.add_option("--height", height, "Timed image height")->capture_default_str();
  app.add_option("--set", sets, "Override a scene field");
  bool skip_table = false;
  int tube_steps = 8;
  app.add_flag("--skip-table", skip_table, "Only the boundary-tube comparison");
  app.add_option("--tube-steps", tube_steps, "Adaptive steps of the tube on/off timing")->capture_default_str();
  std::vector<int> compare_steps{8}, compare_threads{1, 2};
  bool compare_only = false;
  app.add_option("--compare-steps", compare_steps, "Adaptive steps of the old/new comparison")->delimiter(',');
  app.add_option("--compare-threads", compare_threads, "Thread counts of the old/new comparison")->delimiter(',');
  app.add_flag("--compare-only", compare_only, "Only the old/new comparison");
  std::vector<int> refine_blocks{8, 16};
  int refine_converged = 1024;
  double refine_tolerance = 0.01;
  bool refine_only = false;
  app.add_option("--refine-blocks", refine_blocks, "narrowbeam.pixel_block values against every pixel (none: skip)")
      ->delimiter(',');
  app.add_option("--refine-tolerance", refine_tolerance, "narrowbeam.pixel_tolerance of those rows")->capture_default_str();
  app.add_option("--refine-converged", refine_converged, "Steps of the full-size reference of those rows")
      ->capture_default_str();
  app.add_flag("--refine-only", refine_only, "Only the refinement comparison");
  CLI11_PARSE(app, argc, argv);
  const auto scene_with = [&](int w, int h, const std::string& march, const std::vector<std::string>& extra = {}) {
    std::vector<std::string> s = sets;
    s.push_back(fmt::format("camera.width={}", w));
    s.push_back(fmt::format("camera.height={}", h));
    s.push_back("narrowbeam.march=" + march);
    s.insert(s.end(), extra.begin(), extra.end());
    return bs::load_scene(scene_path, s);
  };
  const int eh = std::max(1, error_width * height / width);
  const auto method = bs::nb::make_render_method("proposed");
  bs::RunSettings rs;
  rs.quiet = true;
  rs.samples = static_cast<uint64_t>(converged);
  // The small converged image (not needed by --refine-only).
  const bs::RunResult ref = refine_only ? bs::RunResult{} : [&] {
    bs::ThreadLimit all(threads);
    return method->run(scene_with(error_width, eh, "adaptive"), rs);
  }();
  if (!refine_only) {
    // Old (scalar) and new (vector kernel) alternated in one process.
    const auto old_path = bs::nb::make_proposed_method(false), new_path = bs::nb::make_proposed_method(true);
    const bs::Scene small = scene_with(error_width, eh, "adaptive"), full = scene_with(width, height, "adaptive");
    double load[3] = {0, 0, 0};
    if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
      if (std::fscanf(f, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3) load[0] = -1;
      std::fclose(f);
    }
    fmt::print("# old (scalar) vs new (vector kernel) path, adaptive march, {}x{}, best of {} alternated runs; "
               "load average {:.2f} {:.2f} {:.2f}\n",
               width, height, repeats, load[0], load[1], load[2]);
    // CPU ms / threads: process CPU time of pre-process + render over the thread
    // count, what the run costs on idle cores when the machine is loaded.
    fmt::print("| threads | steps | path | pre-process ms | render ms | total ms | CPU ms / threads | rel. L2 vs converged | total new/old | CPU new/old |\n");
    fmt::print("|---|---|---|---|---|---|---|---|---|---|\n");
    for (int th : compare_threads) {
      bs::ThreadLimit limit_c(th);
      for (int n : compare_steps) {
        rs.samples = static_cast<uint64_t>(n);
        double pre[2] = {1e30, 1e30}, run[2] = {1e30, 1e30}, tot[2] = {1e30, 1e30}, cpu[2] = {1e30, 1e30};
        for (int k = 0; k < repeats; ++k)
          for (int p = 0; p < 2; ++p) {
            const double c0 = cpu_seconds();
            const bs::RunResult r = (p == 0 ? old_path : new_path)->run(full, rs);
            cpu[p] = std::min(cpu[p], (cpu_seconds() - c0) / th);
            pre[p] = std::min(pre[p], r.preprocess_seconds);
            run[p] = std::min(run[p], r.run_seconds);
            tot[p] = std::min(tot[p], r.preprocess_seconds + r.run_seconds);
          }
        for (int p = 0; p < 2; ++p) {
          const Err e = error((p == 0 ? old_path : new_path)->run(small, rs).out.channel("medium"), ref.out.channel("medium"));
          fmt::print("| {} | {} | {} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.2e} | {} | {} |\n", th, n,
                     p == 0 ? "old" : "new", pre[p] * 1e3, run[p] * 1e3, tot[p] * 1e3, cpu[p] * 1e3, e.rel_l2,
                     p == 0 ? std::string("") : fmt::format("{:.3f}", tot[1] / tot[0]),
                     p == 0 ? std::string("") : fmt::format("{:.3f}", cpu[1] / cpu[0]));
        }
        std::fflush(stdout);
      }
    }
    if (compare_only) return 0;
  }
  if (!refine_blocks.empty()) {
    // Image-space refinement (render/pixel_refine.h) against every pixel, both
    // with the vector kernel, alternated in this process. Interpolation error
    // depends on the resolution, so the error here is measured on the timed
    // image itself, against every pixel at --refine-converged steps.
    const bs::Scene full = scene_with(width, height, "adaptive");
    rs.samples = static_cast<uint64_t>(refine_converged);
    const bs::RunResult conv = [&] {
      bs::ThreadLimit all(threads);
      return method->run(full, rs);
    }();
    fmt::print("\n# image-space refinement vs every pixel, adaptive march, {}x{}, best of {} alternated runs; error vs "
               "every pixel at {} steps on the same {}x{} image\n",
               width, height, repeats, refine_converged, width, height);
    fmt::print("| threads | steps | pixels | evaluated | pre-process ms | render ms | total ms | rel. L2 vs converged | max rel. (>1% of peak) | total / every pixel |\n");
    fmt::print("|---|---|---|---|---|---|---|---|---|---|\n");
    std::vector<int> blocks{1};  // every pixel first, the baseline of the ratio
    blocks.insert(blocks.end(), refine_blocks.begin(), refine_blocks.end());
    std::vector<bs::Scene> scenes;
    for (int b : blocks)
      scenes.push_back(scene_with(width, height, "adaptive",
                                  {fmt::format("narrowbeam.pixel_block={}", b),
                                   fmt::format("narrowbeam.pixel_tolerance={}", refine_tolerance)}));
    for (int th : compare_threads) {
      bs::ThreadLimit limit_r(th);
      for (int n : compare_steps) {
        rs.samples = static_cast<uint64_t>(n);
        std::vector<double> pre(blocks.size(), 1e30), run(blocks.size(), 1e30), tot(blocks.size(), 1e30);
        std::vector<bs::RunResult> last(blocks.size());
        for (int k = 0; k < repeats; ++k)
          for (size_t p = 0; p < blocks.size(); ++p) {
            last[p] = method->run(scenes[p], rs);
            pre[p] = std::min(pre[p], last[p].preprocess_seconds);
            run[p] = std::min(run[p], last[p].run_seconds);
            tot[p] = std::min(tot[p], last[p].preprocess_seconds + last[p].run_seconds);
          }
        for (size_t p = 0; p < blocks.size(); ++p) {
          const Err e = error(last[p].out.channel("medium"), conv.out.channel("medium"));
          const auto it = last[p].out.meta.find("pixels_evaluated_fraction");
          fmt::print("| {} | {} | {} | {} | {:.1f} | {:.1f} | {:.1f} | {:.2e} | {:.2e} | {} |\n", th, n,
                     blocks[p] == 1 ? std::string("every") : fmt::format("block {}", blocks[p]),
                     it == last[p].out.meta.end() ? std::string("1") : it->second, pre[p] * 1e3, run[p] * 1e3,
                     tot[p] * 1e3, e.rel_l2, e.max_rel, p == 0 ? std::string("") : fmt::format("{:.3f}", tot[p] / tot[0]));
        }
        std::fflush(stdout);
      }
    }
    if (refine_only) return 0;
  }
  bs::ThreadLimit limit(threads);
  fmt::print("# proposed renderer, {} ({}x{} timed, {} threads); error vs adaptive at {} steps on {}x{}\n",
             scene_path, width, height, threads, converged, error_width, eh);
  fmt::print("# tube: pixels marched {}, mean marched fraction of the view ray {}\n",
             ref.out.meta.at("tube_pixels_fraction"), ref.out.meta.at("tube_mean_fraction"));
  // CPU ms / threads is what the render costs on an otherwise idle machine (the
  // wall time includes whatever else runs on the cores).
  fmt::print("| march | steps | rel. L2 error | max rel. error (>1% of peak) | render wall ms | CPU ms / threads (render + pre-process) | pre-process wall ms |\n");
  fmt::print("|---|---|---|---|---|---|---|\n");
  for (const std::string march : {"uniform", "adaptive"}) {
    if (skip_table) break;
    const bs::Scene small = scene_with(error_width, eh, march), full = scene_with(width, height, march);
    bool reached = false;
    for (int n : steps) {
      rs.samples = static_cast<uint64_t>(n);
      const bs::RunResult e = method->run(small, rs);
      const Err err = error(e.out.channel("medium"), ref.out.channel("medium"));
      double best = 1e30, pre = 1e30, cpu = 1e30;
      for (int k = 0; k < repeats; ++k) {
        const double c0 = cpu_seconds();
        const bs::RunResult r = method->run(full, rs);
        cpu = std::min(cpu, cpu_seconds() - c0);
        best = std::min(best, r.run_seconds);
        pre = std::min(pre, r.preprocess_seconds);
      }
      const bool first = !reached && err.rel_l2 <= 0.01;
      reached = reached || first;
      fmt::print("| {} | {} | {:.2e} | {:.2e} | {:.1f}{} | {:.1f} | {:.1f} |\n", march, n, err.rel_l2, err.max_rel,
                 best * 1e3, first ? " (first <= 1%)" : "", cpu / threads * 1e3, pre * 1e3);
      std::fflush(stdout);
    }
  }
  // What the boundary tube saves and what it costs: converged images with the
  // tube on and off (difference = the accuracy cost), and the run time at
  // --tube-steps adaptive steps.
  {
    std::vector<std::string> off_sets = sets;
    off_sets.push_back("narrowbeam.tube=false");
    const auto with = [&](const std::vector<std::string>& base, int w, int h) {
      std::vector<std::string> s2 = base;
      s2.push_back(fmt::format("camera.width={}", w));
      s2.push_back(fmt::format("camera.height={}", h));
      s2.push_back("narrowbeam.march=adaptive");
      return bs::load_scene(scene_path, s2);
    };
    rs.samples = static_cast<uint64_t>(converged);
    const bs::RunResult off = method->run(with(off_sets, error_width, eh), rs);
    const Err cost = error(ref.out.channel("medium"), off.out.channel("medium"));
    rs.samples = static_cast<uint64_t>(tube_steps);
    double t_on = 1e30, t_off = 1e30, c_on = 1e30, c_off = 1e30;
    for (int k = 0; k < repeats; ++k) {
      double c0 = cpu_seconds();
      t_on = std::min(t_on, method->run(with(sets, width, height), rs).run_seconds);
      c_on = std::min(c_on, cpu_seconds() - c0);
      c0 = cpu_seconds();
      t_off = std::min(t_off, method->run(with(off_sets, width, height), rs).run_seconds);
      c_off = std::min(c_off, cpu_seconds() - c0);
    }
    fmt::print("\n# boundary tube (psi_threshold {}): converged tube-on vs tube-off image: rel. L2 {:.2e}, max rel. {:.2e}\n",
               ref.out.meta.at("psi_threshold"), cost.rel_l2, cost.max_rel);
    fmt::print("# adaptive {} steps: tube on {:.1f} ms wall / {:.1f} CPU ms per thread, tube off {:.1f} ms wall / {:.1f} CPU ms per thread\n",
               tube_steps, t_on * 1e3, c_on / threads * 1e3, t_off * 1e3, c_off / threads * 1e3);
  }
  return 0;
}
