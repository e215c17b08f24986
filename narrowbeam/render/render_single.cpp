// "single": deterministic single scattering from every beam (Eq. 56 without
// the I_d term), integrated per pixel by adaptive Gauss-Kronrod in the
// equiangular angle to 1e-7 relative (single_scatter.h). View rays end at the
// first surface; shadow rays from the source cut the beam at surfaces exactly.
// The integration interval is the view ray inside the ball of radius `reach`
// around each source (render_setup.h).
#include <fmt/format.h>

#include "core/error.h"
#include "core/progress.h"
#include "render/image_loop.h"
#include "render/pencil_splat.h"
#include "render/render_methods.h"
#include "render/render_setup.h"
#include "render/single_scatter.h"

namespace bs::nb {
namespace {

class SingleMethod : public Method {
 public:
  std::string name() const override { return "single"; }
  bool produces_psi() const override { return false; }
  bool deterministic() const override { return true; }
  std::string version() const override { return "1"; }
  RunResult run(const Scene& scene, const RunSettings& settings) const override {
    const Camera& cam = scene.require_camera();
    const RenderOptions opt = render_options(scene, settings);
    const double t_pre = now_seconds();
    const Geometry geometry = scene.make_geometry();
    std::vector<SingleScatter> ss;
    std::vector<BeamExtent> ext;
    for (size_t b = 0; b < scene.beams.size(); ++b) {
      ss.emplace_back(scene, geometry, static_cast<int>(b));
      ext.push_back(beam_extent(scene, geometry, static_cast<int>(b), opt));
    }
    const double pre = now_seconds() - t_pre;
    const double t_splat = now_seconds();
    std::vector<double> pencil(static_cast<size_t>(cam.width()) * cam.height(), 0.0);
    for (size_t b = 0; b < scene.beams.size(); ++b)
      splat_pencil_beam(scene, geometry, static_cast<int>(b), ext[b].axis, pencil);
    const double splat_s = now_seconds() - t_splat;
    LoopResult lr = render_pixels(cam, settings, "single", false, [&](int x, int y) {
      const ViewRay v = view_ray(cam, geometry, x, y);
      PixelOut p;
      p.single = pencil[static_cast<size_t>(y) * cam.width() + x];
      for (size_t b = 0; b < ss.size(); ++b) {
        double t0, t1;
        if (clip_to_ball(v.ray, scene.beams[b].position(), ext[b].reach, v.t_end, &t0, &t1))
          p.single += ss[b].integrate(v.ray, t0, t1, kSingleRelTol);
      }
      return p;
    });
    RunResult r;
    r.out = std::move(lr.image);
    add_common_meta(r.out, name(), scene, 0, pre, lr.seconds + splat_s);
    r.out.meta["integrator"] = fmt::format("adaptive Gauss-Kronrod (7,15) in the equiangular angle, rel_tol {}", kSingleRelTol);
    r.preprocess_seconds = pre;
    r.run_seconds = lr.seconds + splat_s;
    r.samples_done = 0;
    r.interrupted = lr.interrupted;
    return r;
  }
};

}  // namespace

std::unique_ptr<Method> make_single_method() { return std::make_unique<SingleMethod>(); }

}  // namespace bs::nb
