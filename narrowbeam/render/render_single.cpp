// "single": deterministic single scattering from every beam (Eq. 56 without
// the I_d term), integrated per pixel by adaptive Gauss-Kronrod in the
// equiangular angle to 1e-7 relative (single_scatter.h). View rays end at the
// first surface; shadow rays from the source cut the beam at surfaces exactly.
// The integration interval is the view ray inside the ball of radius `reach`
// around each source (render_setup.h).
#include <fmt/format.h>

#include "render/image_loop.h"
#include "render/render_methods.h"
#include "render/render_setup.h"

namespace bs::nb {
namespace {

class SingleMethod : public RenderMethod {
 public:
  SingleMethod() : RenderMethod("single", "1") {}
  RunResult run(const Scene& scene, const RunSettings& settings) const override {
    const Camera& cam = scene.require_camera();
    const RenderOptions opt = render_options(scene, settings);
    const SingleBeams sb(scene, opt);
    const PixelRefine refine = pixel_refine(scene, opt.pixel_block, opt.pixel_tolerance);
    LoopResult lr = render_pixels(
        cam, settings, "single", false,
        [&](int x, int y) {
          const ViewRay v = view_ray(cam, sb.geometry, x, y);
          PixelOut p;
          p.single = sb.pixel_single(v, x, y, kSingleRelTol);
          p.t_end = v.t_end;
          return p;
        },
        &refine);
    const double run_s = lr.seconds + sb.splat_s;
    RunResult r = loop_result(std::move(lr), scene, 0, sb.preprocess_s, run_s, &refine);
    r.out.meta["integrator"] = fmt::format("adaptive Gauss-Kronrod (7,15) in the equiangular angle, rel_tol {}", kSingleRelTol);
    return r;
  }
};

}  // namespace

std::unique_ptr<Method> make_single_method() { return std::make_unique<SingleMethod>(); }

}  // namespace bs::nb
