// pathtracer SCENE.json --spp N | --time S [--seed --threads --set --out --resume]
// Thin main over bs_pathtracer: writes the EXR (atomically, also as periodic
// checkpoints) and a PNG preview of channel "total", the two together (both
// written and verified before either replaces an old file). After Ctrl-C /
// SIGTERM it writes what it has, with its true sample count, and exits 130.
// A non-finite value anywhere in the image (a checkpoint or the end) writes
// OUT.nonfinite.exr instead and exits 3 (core/util/output_check.h).
#include <fmt/format.h>

#include <filesystem>
#include <tuple>
#include <type_traits>
#include <variant>

#include "core/cli.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/interrupt.h"
#include "core/util/output_check.h"
#include "core/util/parallel.h"
#include "pathtracer/pathtracer_method.h"

int main(int argc, char** argv) {
  CLI::App app("Volumetric path tracer: the ground-truth images of beamshaft");
  bs::one_line_errors(app, "pathtracer");
  bs::CommonOptions common;
  bs::add_common_options(app, common, "pathtracer.exr");
  uint64_t spp = 0;
  double time_limit = 0, checkpoint = 30;
  std::string resume, strategies = "auto", png, guide_light, guide_camera;
  bs::pt::PathTracerOptions opt;
  app.add_option("--spp", spp, "Paths per pixel (passes); default 64 unless --time is given")
      ->check(CLI::Range(decltype(spp){0}, decltype(spp){10000000}));  // 1e7 passes: beyond is a typo
  app.add_option("--time", time_limit, "Render for this many seconds (stops after the pass that crosses it)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--resume", resume, "Continue a partial output of the same scene, seed and options");
  app.add_option("--strategies", strategies,
                 "Strategies: dist, eq, bp, line (last vertex), lt, join (light subpaths), lguide, cguide (guided light / camera walks) joined by '+' (every beam), auto (the six, bp and line for B_l < 1e-3, lguide where it pays), full (all, every beam), baseline (= dist)")
      ->capture_default_str();
  // Straight into the options (defaults shown), in --help's order.
  using Field = std::variant<int*, double*, bool*, std::string*>;
  const std::tuple<const char*, Field, const char*> fields[] = {
      {"--max-depth", &opt.max_depth, "Maximum scattering events per path (1 = single scattering)"},
      {"--rr-depth", &opt.rr_depth, "Russian roulette from this many events on"},
      {"--rr-tail-depth", &opt.rr_tail_depth,
       "From this many events on the camera walk's survival is also multiplied by --rr-tail (0 = off)"},
      {"--rr-tail", &opt.rr_tail, "With --rr-tail-depth: the tail's survival factor, (0, 1]"},
      {"--line-splats", &opt.line_splats, "Light-traced samples per pixel, pass and beam (strategy line)"},
      {"--light-paths", &opt.light_paths, "Light subpaths per pixel, pass and beam (strategy lt)"},
      {"--guide-light", &guide_light,
       "Guide the light subpaths toward the camera's learned importance: on, off, auto "
       "(default: what --strategies says; auto = where it pays)"},
      {"--guide-camera", &guide_camera,
       "Guide the camera paths toward the learned scattered radiance: on, off, auto (default: --strategies)"},
      {"--guide-fraction", &opt.guide_fraction, "Share of a guided walk's directions drawn from its guide"},
      {"--guide-paths", &opt.guide_paths, "Training paths per pixel (and beam) for each guide"},
      {"--join-pool", &opt.join_pool,
       "Share the joins' light subpaths among a pass's camera paths (0: one per camera path, as pt-2)"},
      {"--guide-camera-passes", &opt.guide_camera_passes,
       "With camera guiding: train it from this many unguided passes of camera paths (0: from light subpaths)"},
      {"--join-pool-size", &opt.join_pool_size, "With --join-pool: subpaths per beam and pass in the pool"},
      {"--join-subpaths", &opt.join_subpaths, "With --join-pool: light subpaths per beam joined to each camera vertex"},
      {"--join-candidates", &opt.join_candidates,
       "With --join-pool: pool subpaths per beam each camera vertex resamples its joins from (0 = off, -1 = auto)"},
      {"--join-thinning", &opt.join_thinning, "Roulette on joins whose vertices face away (threshold; 0 = off)"},
      {"--join-range", &opt.join_range,
       "With --join-thinning: also thin joins by their distance beyond this many mean free paths (0 = off)"},
      {"--checkpoint", &checkpoint, "Write the partial image every this many seconds (0 = never)"}};
  for (const auto& [name, field, help] : fields)
    std::visit(
        [&, name = name, help = help](auto* v) {
          CLI::Option* o = app.add_option(name, *v, help);
          if constexpr (!std::is_same_v<decltype(v), std::string*>) o->capture_default_str();  // strings: no default
        },
        field);
  app.add_option("--png", png, "PNG preview path (default: --out with .png; 'none' for no preview)");
  bs::PreviewOptions preview;
  bs::add_preview_options(app, preview);
  if (const int rc = bs::parse_cli(app, argc, argv, "pathtracer"); rc >= 0) return rc;
  return bs::run_tool("pathtracer", [&]() -> int {
    bs::pt::set_strategies(opt, strategies);
    if (!guide_light.empty()) opt.guide_light = bs::pt::parse_guiding(guide_light, "--guide-light");
    if (!guide_camera.empty()) opt.guide_camera = bs::pt::parse_guiding(guide_camera, "--guide-camera");
    const bs::Scene scene = bs::load_common(common);
    if (common.dump_scene) {
      fmt::print("{}\n", scene.effective.dump(2));
      return 0;
    }
    scene.require_camera();
    bs::check_writable(common.out);
    if (png == "none") png.clear();
    else if (png.empty()) png = std::filesystem::path(common.out).replace_extension(".png").string();
    if (!png.empty()) bs::check_writable(png);
    bs::Image previous;
    if (!resume.empty()) previous = bs::read_exr(resume);
    const auto meta = bs::common_metadata(scene, common, "pathtracer");
    auto finish = [&](bs::Image img) {
      for (const auto& [k, v] : meta)
        if (!img.meta.count(k)) img.meta[k] = v;
      bs::require_finite_output(img, common.out);
      return img;
    };
    opt.checkpoint_seconds = checkpoint;
    opt.checkpoint = [&](const bs::Image& img) { bs::write_exr(common.out, finish(img)); };
    const auto method = bs::pt::make_pathtracer_method(opt);
    bs::RunSettings rs;
    rs.seed = common.seed;
    rs.threads = common.threads;
    rs.quiet = common.quiet;
    rs.samples = spp;
    rs.time_limit = time_limit;
    rs.resume = resume.empty() ? nullptr : &previous;
    bs::ThreadLimit limit(common.threads);
    bs::install_interrupt_handler();
    bs::RunResult r = method->run(scene, rs);
    const bs::Image img = finish(std::move(r.out));
    bs::OutputSet outputs;
    outputs.add(common.out, bs::byte_view(bs::encode_exr(img, common.out)));
    if (!png.empty()) outputs.add(png, bs::byte_view(bs::encode_png_preview(img, "total", png, preview)));
    outputs.commit();
    if (!common.quiet)
      fmt::print(stderr, "pathtracer: {} paths per pixel in {:.2f} s -> {}{}\n", r.samples_done, r.run_seconds,
                 common.out, r.interrupted ? " (interrupted)" : "");
    return r.interrupted ? 130 : 0;
  });
}
