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

namespace bs::nb {

struct PixelOut {
  double single = 0, multiple = 0;  // radiance, W/(m^2 sr)
  double tube_fraction = -1;        // < 0: not recorded
};

struct LoopResult {
  Image image;  // channels medium, single, multiple (+ tube_fraction when recorded)
  bool interrupted = false;
  double seconds = 0;
};

LoopResult render_pixels(const Camera& cam, const RunSettings& settings, const std::string& label, bool tube_channel,
                         const std::function<PixelOut(int x, int y)>& pixel);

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
  RunResult loop_result(LoopResult&& lr, const Scene& scene, uint64_t samples, double preprocess_s,
                        double run_s) const;

 private:
  std::string name_, version_;
};

}  // namespace bs::nb
