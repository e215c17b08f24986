#pragma once
// The pixel loop shared by the renderers: rows in parallel (each pixel is a
// pure function of its index, so the image is bit-identical for any thread
// count), a progress bar, and SIGINT/SIGTERM polling (interrupted rows stay 0
// and the result says so).
#include <functional>
#include <string>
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

// Meta keys every renderer writes (method, samples, timings, options).
void add_common_meta(Image& img, const std::string& method, const Scene& scene, uint64_t samples,
                     double preprocess_s, double wall_s);

}  // namespace bs::nb
