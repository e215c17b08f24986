#include "render/image_loop.h"

#include <atomic>

#include <fmt/format.h>

#include "core/util/interrupt.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"

namespace bs::nb {

LoopResult render_pixels(const Camera& cam, const RunSettings& settings, const std::string& label, bool tube_channel,
                         const std::function<PixelOut(int x, int y)>& pixel, const PixelRefine* refine) {
  const double start = now_seconds();
  const int w = cam.width(), h = cam.height();
  LoopResult r;
  r.image = Image(w, h);
  // add_channel may reallocate the planes: take the references only after the last one.
  r.image.add_channel("medium");
  r.image.add_channel("single");
  r.image.add_channel("multiple");
  if (tube_channel) r.image.add_channel("tube_fraction");
  std::vector<float>& med = r.image.data[r.image.channel_index("medium")];
  std::vector<float>& one = r.image.data[r.image.channel_index("single")];
  std::vector<float>& mul = r.image.data[r.image.channel_index("multiple")];
  std::vector<float>* tube = tube_channel ? &r.image.data[r.image.channel_index("tube_fraction")] : nullptr;
  const auto store = [&](size_t i, const PixelOut& p) {
    one[i] = static_cast<float>(p.single);
    mul[i] = static_cast<float>(p.multiple);
    med[i] = static_cast<float>(p.single + p.multiple);
    if (tube) (*tube)[i] = static_cast<float>(p.tube_fraction);
  };
  if (refine && refine->block >= 2) {
    const uint64_t passes = static_cast<uint64_t>(refine_passes(refine->block));
    Progress progress(label, passes, settings.quiet);
    uint64_t done = 0;
    std::vector<PixelOut> px;
    const RefineResult rr = refine_pixels(cam, *refine, pixel, px, [&] {
      if (done < passes) ++done, progress.add(1);
    });
    progress.finish();
    for (size_t i = 0; i < px.size(); ++i) store(i, px[i]);
    r.interrupted = rr.interrupted;
    r.evaluated = rr.evaluated;
    r.seconds = now_seconds() - start;
    return r;
  }
  Progress progress(label, static_cast<uint64_t>(h), settings.quiet);
  std::atomic<bool> stopped{false};
  parallel_for(static_cast<size_t>(h), [&](size_t yi) {
    if (stopped.load(std::memory_order_relaxed) || interrupted()) {
      stopped = true;
      return;
    }
    const int y = static_cast<int>(yi);
    for (int x = 0; x < w; ++x) store(static_cast<size_t>(y) * w + x, pixel(x, y));
    progress.add(1);
  });
  progress.finish();
  r.interrupted = stopped.load();
  r.evaluated = static_cast<size_t>(w) * h;
  r.seconds = now_seconds() - start;
  return r;
}

PixelRefine pixel_refine(const Scene& scene, int block, double tolerance) {
  PixelRefine p;
  p.block = block;
  p.tolerance = tolerance;
  for (const BeamLight& b : scene.beams) p.axes.push_back(Ray{b.position(), b.direction()});
  return p;
}

RunResult RenderMethod::loop_result(LoopResult&& lr, const Scene& scene, uint64_t samples, double preprocess_s,
                                    double run_s, const PixelRefine* refine) const {
  RunResult r;
  if (refine && refine->block >= 2) {
    const double n = static_cast<double>(lr.image.width) * lr.image.height;
    lr.image.meta["pixel_block"] = std::to_string(refine->block);
    lr.image.meta["pixel_tolerance"] = fmt::format("{}", refine->tolerance);
    lr.image.meta["pixels_evaluated_fraction"] = fmt::format("{:.4f}", n > 0 ? static_cast<double>(lr.evaluated) / n : 0.0);
  }
  r.out = std::move(lr.image);
  Image& img = r.out;
  img.meta["method"] = name();
  img.meta["samples"] = std::to_string(samples);
  img.meta["wall_time_s"] = std::to_string(run_s);
  img.meta["preprocess_s"] = std::to_string(preprocess_s);
  img.meta["pixel_sampling"] = "centre";
  img.meta["scene"] = scene.effective.dump();
  img.meta["derived"] = scene.derived().dump();
  r.preprocess_seconds = preprocess_s;
  r.run_seconds = run_s;
  r.samples_done = lr.interrupted ? 0 : samples;
  r.interrupted = lr.interrupted;
  return r;
}

}  // namespace bs::nb
