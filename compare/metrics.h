#pragma once
// Error of a method's output x against a reference ref over a region
// (docs/compare-output.md). With the region's elements i:
//   rel_rms     = sqrt(sum (x_i - ref_i)^2) / sqrt(sum ref_i^2)
//   rel_i       = |x_i - ref_i| / max(|ref_i|, eps_floor),
//                 eps_floor = floor_fraction * max_i |ref_i|
//   max_rel     = max_i rel_i;  p95_rel = 95th percentile of rel_i, linear
//                 interpolation between order statistics (numpy's default)
//   noise_floor = sqrt(sum var_ref_i) / sqrt(sum ref_i^2): the rel_rms an
//                 exact method would show against this reference (in expectation
//                 of the squared error)
//   method_noise = the same with the method's own variance (Monte Carlo methods)
//   above_noise = rel_rms > factor * noise_floor
//   rel_rms_se  = standard error of rel_rms from the noise of both inputs:
//                 with d_i = x_i - ref_i and v_i = var_ref_i + var_x_i,
//                 se(rel_rms^2) = sqrt(4 sum d_i^2 v_i + 2 sum v_i^2) / sum ref_i^2
//                 (Gaussian errors), se(rel_rms) = se(rel_rms^2) / (2 rel_rms).
//                 How much rel_rms would move with another seed; what
//                 `compare regress` allows an error to grow by.
// A non-finite x_i makes rel_rms, max_rel and p95_rel NaN (null in JSON) and
// above_noise true: a broken output is never reported as accurate.
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/scene.h"
#include "sweep.h"

namespace bs::cmp {

struct Region {
  std::vector<uint8_t> mask;  // 1 = scored
  std::string description;    // for the results row
};

// image: every pixel. psi: every (z, r) bin with r bin index j >= psi_axis_bins
// (bins at the axis hold the 1/r spike, whose bin average is dominated by how
// each method resolves the singularity, not by the physics compared).
Region make_region(const std::string& kind, int width, int height, const MetricsSpec& m);

struct Metrics {
  double rel_rms = 0, max_rel = 0, p95_rel = 0, noise_floor = 0, method_noise = 0, rel_rms_se = 0;
  bool above_noise = false;
  size_t elements = 0, non_finite = 0;
};

Metrics compute_metrics(const std::vector<float>& x, const std::vector<float>* x_var, const std::vector<float>& ref,
                        const std::vector<float>* ref_var, const Region& region, const MetricsSpec& m);

// 95th (or any q in [0, 1]) percentile with linear interpolation; v is reordered.
double percentile(std::vector<double>& v, double q);

}  // namespace bs::cmp
