// "proposed": the paper's ray marcher (section 4): pre-process of the beam
// parameters per beam (timed apart), then per pixel Eq. 56 inside the
// boundary tube (proposed_beam.h). Several beams add.
#include <fmt/format.h>

#include "core/progress.h"
#include "render/image_loop.h"
#include "render/pencil_splat.h"
#include "render/proposed_beam.h"
#include "render/render_methods.h"

namespace bs::nb {
namespace {

class ProposedMethod : public Method {
 public:
  explicit ProposedMethod(bool vector) : vector_(vector) {}
  std::string name() const override { return "proposed"; }
  bool produces_psi() const override { return false; }
  bool deterministic() const override { return true; }
  std::string version() const override { return "1"; }
  RunResult run(const Scene& scene, const RunSettings& settings) const override {
    const Camera& cam = scene.require_camera();
    RenderOptions opt = render_options(scene, settings);
    opt.vector = vector_;
    const double t_pre = now_seconds();
    const Geometry geometry = scene.make_geometry();
    std::vector<ProposedBeam> beams;
    beams.reserve(scene.beams.size());
    for (size_t b = 0; b < scene.beams.size(); ++b) {
      beams.emplace_back(scene, geometry, static_cast<int>(b), opt);
      if (!beams.back().axis_warning().empty() && !settings.quiet)
        fmt::print(stderr, "beam {}: {}\n", b, beams.back().axis_warning());
    }
    const double pre = now_seconds() - t_pre;
    const double t_splat = now_seconds();
    std::vector<double> pencil(static_cast<size_t>(cam.width()) * cam.height(), 0.0);
    for (size_t b = 0; b < scene.beams.size(); ++b)
      splat_pencil_beam(scene, geometry, static_cast<int>(b), beams[b].extent().axis, pencil);
    const double splat_s = now_seconds() - t_splat;
    LoopResult lr = render_pixels(cam, settings, "proposed", true, [&](int x, int y) {
      const ViewRay v = view_ray(cam, geometry, x, y);
      PixelOut p;
      p.single = pencil[static_cast<size_t>(y) * cam.width() + x];
      double marched = 0, full = 0;
      for (const ProposedBeam& b : beams) {
        const ProposedBeam::Result r = b.render(v.ray, v.t_end);
        p.single += r.single;
        p.multiple += r.multiple;
        marched += r.marched;
        full += r.untruncated;
      }
      p.tube_fraction = full > 0 ? marched / full : 0.0;
      return p;
    });
    RunResult r;
    r.out = std::move(lr.image);
    add_common_meta(r.out, name(), scene, static_cast<uint64_t>(opt.steps), pre, lr.seconds + splat_s);
    r.out.meta["steps"] = std::to_string(opt.steps);
    r.out.meta["march"] = to_string(opt.march);
    r.out.meta["nodes_per_ray"] =
        opt.march == MarchScheme::Uniform
            ? fmt::format("{} equal steps, both terms", opt.steps)
            : fmt::format("Psi term ~{} Gauss-Legendre nodes (asinh variable, 8-node panels), single term ~{} (equiangular)",
                          opt.steps, std::max(2, opt.steps / 2));
    r.out.meta["tube"] = opt.tube ? "on" : "off";
    r.out.meta["m2_variant"] = to_string(opt.m2);
    r.out.meta["ms_phase"] = to_string(opt.ms);
    r.out.meta["ms_phase_reading"] =
        opt.ms == MsReading::Transport
            ? "P_MS = exp(-theta^2/(2u))/N, u = 1 - exp(-l), l = sigma_s (1-g) zeta(z) d/z, r_z = z/3, d = z/3 + |r - r_z|"
            : "P_MS = p(theta/sqrt(u))/N, u = 1 - exp(-l), l = sigma_s zeta(z) d/z, r_z = z/3, d = z/3 + |r - r_z|";
    r.out.meta["psi_threshold"] = fmt::format("{}", opt.psi_th);
    // Per beam, comma separated: the samples used (choose_axis_samples) and their estimated error.
    std::string axes, reach, samples, interp;
    for (const ProposedBeam& b : beams) {
      samples += fmt::format("{}{}", samples.empty() ? "" : ",", b.params().z.size() - 1);
      interp += fmt::format("{}{:.3g}", interp.empty() ? "" : ",", axis_interpolation_error(b.params()));
      axes += fmt::format("{}{}", axes.empty() ? "" : ",", b.extent().axis);
      reach += fmt::format("{}{}", reach.empty() ? "" : ",", b.extent().reach);
    }
    r.out.meta["axis_samples"] = samples;
    r.out.meta["axis_interpolation_error"] = interp;
    r.out.meta["axis_length"] = axes;
    r.out.meta["reach"] = reach;
    // Tube statistics: share of pixels marched and mean marched fraction of the view rays.
    const std::vector<float>& tf = r.out.channel("tube_fraction");
    double sum = 0;
    size_t hit = 0;
    for (float f : tf) {
      sum += f;
      hit += f > 0;
    }
    r.out.meta["tube_pixels_fraction"] = fmt::format("{}", tf.empty() ? 0.0 : static_cast<double>(hit) / tf.size());
    r.out.meta["tube_mean_fraction"] = fmt::format("{}", tf.empty() ? 0.0 : sum / tf.size());
    r.preprocess_seconds = pre;
    r.run_seconds = lr.seconds + splat_s;
    r.samples_done = lr.interrupted ? 0 : static_cast<uint64_t>(opt.steps);
    r.interrupted = lr.interrupted;
    return r;
  }

 private:
  bool vector_;
};

}  // namespace

std::unique_ptr<Method> make_proposed_method(bool vector) { return std::make_unique<ProposedMethod>(vector); }

}  // namespace bs::nb
