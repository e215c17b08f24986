// `narrowbeam render SCENE.json --method single|direct|proposed --out FILE.exr`
// Writes the EXR (channels of renderer.h, metadata of core/estimator.h plus
// the renderer's options) and a PNG preview of "medium" beside it, the two
// written and verified before either replaces an old file. A non-finite value
// in the image writes FILE.nonfinite.exr instead and exits 3
// (core/util/output_check.h). --timing-repeats N renders N more times after the
// first (a warm-up: page faults, thread pool, caches) and records the fastest
// as wall_time_s, the protocol compare applies to its own fast methods
// (compare/executor.cpp), so that a program calling this tool once per job
// is timed like the built-in method and not by a cold first render.
#include <fmt/format.h>

#include <memory>

#include "core/cli.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/image.h"
#include "core/util/interrupt.h"
#include "core/util/output_check.h"
#include "core/util/parallel.h"
#include "render/render_cli.h"
#include "render/renderer.h"

namespace bs::nb {
namespace {
struct RenderArgs {
  CommonOptions common;
  std::string method = "proposed";
  std::string png;  // "" = out with .png; "none" = no preview
  PreviewOptions preview;
  uint64_t samples = 0;
  int timing_repeats = 0;
};
std::string png_path(const std::string& out) {
  const size_t dot = out.rfind('.');
  const size_t slash = out.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return out + ".png";
  return out.substr(0, dot) + ".png";
}
}  // namespace

Subcommand add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand("render", "Render the medium part of the image with a narrow-beam renderer");
  add_common_options(*sub, args->common, "render.exr");
  sub->add_option("--method", args->method, "single | direct | proposed")->capture_default_str();
  sub->add_option("--samples", args->samples, "Steps per view ray for proposed (overrides narrowbeam.steps; 0 = scene)");
  sub->add_option("--timing-repeats", args->timing_repeats,
                  "Render this many more times after a warm-up and record the fastest run's time")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  sub->add_option("--png", args->png, "PNG preview path (default: --out with .png; 'none' for no preview)");
  add_preview_options(*sub, args->preview);
  Subcommand s;
  s.app = sub;
  s.run = [args]() -> int {
    const CommonOptions& o = args->common;
    Scene scene = load_common(o);
    if (o.dump_scene) {
      fmt::print("{}\n", scene.effective.dump(2));
      return 0;
    }
    std::unique_ptr<Method> method = make_render_method(args->method);
    scene.require_camera();
    const std::string png = args->png == "none" ? "" : (args->png.empty() ? png_path(o.out) : args->png);
    check_writable(o.out);
    if (!png.empty()) check_writable(png);
    ThreadLimit limit(o.threads);
    install_interrupt_handler();
    RunSettings rs;
    rs.seed = o.seed;
    rs.threads = o.threads;
    rs.quiet = o.quiet;
    rs.samples = args->samples;
    RunResult r = method->run(scene, rs);
    rs.quiet = true;
    int timed = 0;  // the first run was the warm-up; the time is the fastest repeat's
    for (int k = 0; k < args->timing_repeats && !r.interrupted && !interrupted(); ++k) {
      const RunResult q = method->run(scene, rs);  // deterministic: the same image each time
      if (q.interrupted) break;
      if (timed++ == 0 || q.run_seconds + q.preprocess_seconds < r.run_seconds + r.preprocess_seconds)
        r.run_seconds = q.run_seconds, r.preprocess_seconds = q.preprocess_seconds;
    }
    if (timed > 0) r.out.meta["timing"] = fmt::format("min of {} after a warm-up", timed);
    for (auto& [k, v] : common_metadata(scene, o, "narrowbeam render")) r.out.meta.insert_or_assign(k, v);
    r.out.meta["method"] = method->name();
    r.out.meta["method_version"] = method->version();
    r.out.meta["wall_time_s"] = fmt::format("{}", r.run_seconds);
    r.out.meta["preprocess_s"] = fmt::format("{}", r.preprocess_seconds);
    r.out.meta["interrupted"] = r.interrupted ? "true" : "false";
    require_finite_output(r.out, o.out);
    OutputSet outputs;
    outputs.add(o.out, byte_view(encode_exr(r.out, o.out)));
    if (!png.empty()) outputs.add(png, byte_view(encode_png_preview(r.out, "medium", png, args->preview)));
    outputs.commit();
    if (!o.quiet)
      fmt::print(stderr, "narrowbeam render: {} -> {} (pre-process {:.3f} s, render {:.3f} s)\n", method->name(), o.out,
                 r.preprocess_seconds, r.run_seconds);
    return r.interrupted ? 130 : 0;
  };
  return s;
}

}  // namespace bs::nb
