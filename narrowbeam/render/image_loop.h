#pragma once
// The pixel loop shared by the renderers: rows in parallel (each pixel is a
// pure function of its index, so the image is bit-identical for any thread
// count), a progress bar, and SIGINT/SIGTERM polling (interrupted rows stay 0
// and the result says so).
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/estimator.h"
#include "render/pixel_out.h"
#include "render/pixel_refine.h"

namespace bs::nb {


struct LoopResult {
  Image image;  // channels medium, single, multiple (+ tube_fraction when recorded)
  bool interrupted = false;
  double seconds = 0;
  size_t evaluated = 0;  // pixels computed; the others interpolated (pixel_refine.h)
};

// refine: image-space refinement (pixel_refine.h) when given with block >= 2;
// else every pixel is computed.
LoopResult render_pixels(const Camera& cam, const RunSettings& settings, const std::string& label, bool tube_channel,
                         const std::function<PixelOut(int x, int y)>& pixel, const PixelRefine* refine = nullptr);

// The refinement of a scene's options: block and tolerance, every beam's axis.
PixelRefine pixel_refine(const Scene& scene, int block, double tolerance);

// What the three renderers share as Methods: an image, deterministic (no
// .var channels, the seed unused), named and versioned by the subclass.
class RenderMethod : public Method {
 public:
  RenderMethod(std::string name, std::string version) : name_(std::move(name)), version_(std::move(version)) {}
  std::string name() const override { return name_; }
  bool produces_psi() const override { return false; }
  bool deterministic() const override { return true; }
  std::string version() const override { return version_; }

 protected:
  // The result of a pixel loop: its image with the meta keys every renderer
  // writes (method, samples, timings, the scene), the times, and samples_done
  // = samples unless interrupted.
  // With a refinement (block >= 2) also pixel_block, pixel_tolerance and
  // pixels_evaluated_fraction.
  RunResult loop_result(LoopResult&& lr, const Scene& scene, uint64_t samples, double preprocess_s, double run_s,
                        const PixelRefine* refine = nullptr) const;

 private:
  std::string name_, version_;
};

}  // namespace bs::nb
