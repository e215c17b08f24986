#pragma once
// Known limits of image methods ("medium" channel, radiance per unit beam
// power) checked on top of finiteness by test_extreme_pathtracer.cpp and
// test_extreme_narrowbeam_render.cpp. `z` is a tolerance in standard errors
// for Monte Carlo methods (their .var channels); deterministic methods have none.
#include <string>

#include "extreme_cases.h"

namespace bs::extreme {

// Sum of the variance channel of `name`, or 0 when the method writes none.
inline double var_sum(const Image& img, const std::string& name) {
  return img.channel_index(name + ".var") >= 0 ? channel_sum(img, name + ".var") : 0.0;
}

// Checks the limit the case has, if any. run(c) runs the method on another case.
template <class Run>
void check_image_limits(const Case& c, const Image& out, Run&& run) {
  const double sum = channel_sum(out, "medium");
  if (c.name == "albedo=0" || c.name == "zero density everywhere") {
    INFO("no scattering: no scattered light");
    CHECK(channel_max(out, "medium") == 0.0);
  }
  if (c.name == "optical depth 200 to the camera") {
    INFO("e^-200 attenuation");
    CHECK(channel_max(out, "medium") <= 1e-30);
  }
  if (c.name == "B=1e-8") {
    // A delta-forward phase function sends nothing to a camera >= 54 deg off the beam.
    const Image base = run(Case{"base", {}});
    INFO("vanishing phase width: sum " << sum << " vs base " << channel_sum(base, "medium"));
    CHECK(sum <= 1e-6 * channel_sum(base, "medium"));
  }
  if (c.name == "albedo=1e-6") {
    // Single-scattering limit: the multiply scattered part is O(albedo).
    INFO("multiple " << channel_sum(out, "multiple") << " single " << channel_sum(out, "single"));
    CHECK(channel_sum(out, "single") > 0);
    CHECK(channel_sum(out, "multiple") <= 1e-4 * channel_sum(out, "single") + 5 * std::sqrt(var_sum(out, "multiple")));
  }
  if (c.name == "albedo=0.999999999") {
    // No-absorption limit: continuous in albedo at 1.
    const Image one = run(Case{"albedo=1", {"medium.albedo=1"}});
    const double s1 = channel_sum(one, "medium");
    const double tol = 1e-5 * s1 + 5 * std::sqrt(var_sum(out, "medium") + var_sum(one, "medium"));
    INFO("albedo 1-1e-9: " << sum << ", albedo 1: " << s1);
    CHECK(std::abs(sum - s1) <= tol);
  }
}

}  // namespace bs::extreme
