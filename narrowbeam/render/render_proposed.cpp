// "proposed": the paper's ray marcher (section 4): pre-process of the beam
// parameters per beam (timed apart), then per pixel Eq. 56 inside the
// boundary tube (proposed_beam.h). Several beams add.
#include <fmt/format.h>

#include "core/util/progress.h"
#include "render/image_loop.h"
#include "render/pencil_splat.h"
#include "render/proposed_beam.h"
#include "render/render_methods.h"

namespace bs::nb {
namespace {

// The pre-process: every beam's parameters (their axis warnings to stderr unless quiet).
std::vector<ProposedBeam> make_beams(const Scene& scene, const Geometry& geometry, const RenderOptions& opt,
                                     bool quiet) {
  std::vector<ProposedBeam> beams;
  beams.reserve(scene.beams.size());
  for (size_t b = 0; b < scene.beams.size(); ++b) {
    beams.emplace_back(scene, geometry, static_cast<int>(b), opt);
    if (!beams.back().axis_warning().empty() && !quiet) fmt::print(stderr, "beam {}: {}\n", b, beams.back().axis_warning());
  }
  return beams;
}

PixelOut proposed_pixel(const std::vector<ProposedBeam>& beams, const ViewRay& v, double pencil) {
  PixelOut p;
  p.single = pencil;
  double marched = 0, full = 0;
  for (const ProposedBeam& b : beams) {
    const ProposedBeam::Result r = b.render(v.ray, v.t_end);
    p.single += r.single;
    p.multiple += r.multiple;
    marched += r.marched;
    full += r.untruncated;
  }
  p.tube_fraction = full > 0 ? marched / full : 0.0;
  p.t_end = v.t_end;
  return p;
}

// The options as run, and per beam, comma separated: the axis samples used
// (choose_axis_samples), their estimated error, the axis and the reach.
void add_option_meta(Image& img, const RenderOptions& opt, const std::vector<ProposedBeam>& beams) {
  img.meta["steps"] = std::to_string(opt.steps);
  img.meta["march"] = to_string(opt.march);
  img.meta["nodes_per_ray"] =
      opt.march == MarchScheme::Uniform
          ? fmt::format("{} equal steps, both terms", opt.steps)
          : fmt::format("Psi term ~{} Gauss-Legendre nodes (asinh variable, 8-node panels), single term ~{} (equiangular)",
                        opt.steps, std::max(2, opt.steps / 2));
  img.meta["tube"] = opt.tube ? "on" : "off";
  img.meta["m2_variant"] = to_string(opt.m2);
  img.meta["ms_phase"] = to_string(opt.ms);
  img.meta["ms_phase_reading"] =
      opt.ms == MsReading::Transport
          ? "P_MS = exp(-theta^2/(2u))/N, u = 1 - exp(-l), l = sigma_s (1-g) zeta(z) d/z, r_z = z/3, d = z/3 + |r - r_z|"
          : "P_MS = p(theta/sqrt(u))/N, u = 1 - exp(-l), l = sigma_s zeta(z) d/z, r_z = z/3, d = z/3 + |r - r_z|";
  img.meta["psi_threshold"] = fmt::format("{}", opt.psi_th);
  std::string axes, reach, samples, interp;
  for (const ProposedBeam& b : beams) {
    samples += fmt::format("{}{}", samples.empty() ? "" : ",", b.params().z.size() - 1);
    interp += fmt::format("{}{:.3g}", interp.empty() ? "" : ",", axis_interpolation_error(b.params()));
    axes += fmt::format("{}{}", axes.empty() ? "" : ",", b.extent().axis);
    reach += fmt::format("{}{}", reach.empty() ? "" : ",", b.extent().reach);
  }
  img.meta["axis_samples"] = samples;
  img.meta["axis_interpolation_error"] = interp;
  img.meta["axis_length"] = axes;
  img.meta["reach"] = reach;
}

// Tube statistics: share of pixels marched and mean marched fraction of the view rays.
void add_tube_meta(Image& img) {
  const std::vector<float>& tf = img.channel("tube_fraction");
  double sum = 0;
  size_t hit = 0;
  for (float f : tf) {
    sum += f;
    hit += f > 0;
  }
  img.meta["tube_pixels_fraction"] = fmt::format("{}", tf.empty() ? 0.0 : static_cast<double>(hit) / tf.size());
  img.meta["tube_mean_fraction"] = fmt::format("{}", tf.empty() ? 0.0 : sum / tf.size());
}

class ProposedMethod : public RenderMethod {
 public:
  explicit ProposedMethod(bool vector) : RenderMethod("proposed", "1"), vector_(vector) {}
  RunResult run(const Scene& scene, const RunSettings& settings) const override {
    const Camera& cam = scene.require_camera();
    RenderOptions opt = render_options(scene, settings);
    opt.vector = vector_;
    const double t_pre = now_seconds();
    const Geometry geometry = scene.make_geometry();
    const std::vector<ProposedBeam> beams = make_beams(scene, geometry, opt, settings.quiet);
    const double pre = now_seconds() - t_pre;
    const double t_splat = now_seconds();
    std::vector<double> pencil(static_cast<size_t>(cam.width()) * cam.height(), 0.0);
    for (size_t b = 0; b < scene.beams.size(); ++b)
      splat_pencil_beam(scene, geometry, static_cast<int>(b), beams[b].extent().axis, pencil);
    const double splat_s = now_seconds() - t_splat;
    const PixelRefine refine = pixel_refine(scene, opt.pixel_block, opt.pixel_tolerance);
    LoopResult lr = render_pixels(
        cam, settings, "proposed", true,
        [&](int x, int y) {
          return proposed_pixel(beams, view_ray(cam, geometry, x, y), pencil[static_cast<size_t>(y) * cam.width() + x]);
        },
        &refine);
    const double run_s = lr.seconds + splat_s;
    RunResult r = loop_result(std::move(lr), scene, static_cast<uint64_t>(opt.steps), pre, run_s, &refine);
    add_option_meta(r.out, opt, beams);
    add_tube_meta(r.out);
    return r;
  }

 private:
  bool vector_;
};

}  // namespace

std::unique_ptr<Method> make_proposed_method(bool vector) { return std::make_unique<ProposedMethod>(vector); }

}  // namespace bs::nb
