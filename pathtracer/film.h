#pragma once
// Per-pixel accumulation over passes (one pass = one path per pixel plus the
// light-traced splats of that pass). Passes are independent, identically
// distributed batches, so the variance of the mean of channel X is
//   X.var = (S2 - S1^2 / n) / (n (n - 1)),  S1 = sum of pass values, S2 = sum of squares.
// Sums are double and added in pass order per pixel, so the result does not
// depend on threads or on where a run was interrupted and resumed. The exact
// sums travel in the output as "pt.state.<X>.s1.<k>" / ".s2.<k>" channels
// (k = 0..2: the 64 bits of the double as integers of 22, 21 and 21 bits,
// each exact in a float), which --resume reads.
//
// The image sum of each channel is also kept per pass (its S1, S2 over
// passes), so that its standard error counts the correlation between pixels
// that shared light subpaths bring (light tracing, join_pool.h); summing the
// pixels' variances would leave it out. Meta "pt.image_sum.<X>" = "sum se",
// and "pt.state.image_sum" their exact state as hexadecimal doubles.
#include <cstdint>
#include <vector>

#include "core/util/image.h"
#include "pathtracer/integrator.h"

namespace bs::pt {

class Film {
 public:
  Film(int width, int height);
  size_t pixels() const { return n_pix_; }
  uint64_t passes() const { return passes_; }
  // Adds one pass value per channel for pixel p (call in pass order per pixel).
  void add(size_t p, const double* v) {
    double* s1 = &s1_[p * Channels::kCount];
    double* s2 = &s2_[p * Channels::kCount];
    for (int c = 0; c < Channels::kCount; ++c) {
      s1[c] += v[c];
      s2[c] += v[c] * v[c];
    }
  }
  // Adds one pass's image sums, one per channel (call in pass order).
  void add_pass_sum(const double* v) {
    for (int c = 0; c < Channels::kCount; ++c) sum1_[c] += v[c], sum2_[c] += v[c] * v[c];
  }
  void set_passes(uint64_t n) { passes_ = n; }
  // Mean and variance-of-the-mean channels plus the exact state channels.
  Image to_image() const;
  // Restores the sums from an earlier output; throws InputError if it lacks them.
  void load(const Image& img);

 private:
  int w_, h_;
  size_t n_pix_;
  uint64_t passes_ = 0;
  std::vector<double> s1_, s2_;
  double sum1_[Channels::kCount] = {}, sum2_[Channels::kCount] = {};
};

}  // namespace bs::pt
