// Metrics against values computed by hand on tiny images.
#include <catch2/catch.hpp>

#include <cmath>

#include "compare/metrics.h"

using namespace bs::cmp;

TEST_CASE("metrics: relative RMS, max, p95 and noise floor of a 2x2 image by hand", "[compare][metrics]") {
  MetricsSpec m;  // floor_fraction 0.01, factor 3
  const std::vector<float> ref = {1, 2, 3, 4}, x = {1, 2, 3, 5};
  const std::vector<float> ref_var = {0.01f, 0.04f, 0.09f, 0.16f};
  const Region r = make_region("image", 2, 2, m);
  CHECK(r.description == "all pixels");
  const Metrics e = compute_metrics(x, nullptr, ref, &ref_var, r, m);
  // ||x - ref|| = 1, ||ref|| = sqrt(30); noise floor sqrt(0.30) / sqrt(30) = 0.1
  CHECK(e.rel_rms == Approx(1 / std::sqrt(30.0)).epsilon(1e-12));
  CHECK(e.noise_floor == Approx(0.1).epsilon(1e-6));
  // per-element relative errors 0, 0, 0, 1/4; p95 at position 0.95 * 3 = 2.85 -> 0.85 * 0.25
  CHECK(e.max_rel == Approx(0.25).epsilon(1e-12));
  CHECK(e.p95_rel == Approx(0.2125).epsilon(1e-12));
  CHECK(e.elements == 4);
  CHECK_FALSE(e.above_noise);  // 0.183 < 3 * 0.1
  MetricsSpec loose = m;
  loose.above_noise_factor = 1.5;  // 0.183 > 0.15
  CHECK(compute_metrics(x, nullptr, ref, &ref_var, r, loose).above_noise);
}

TEST_CASE("metrics: the method's own noise and a reference without variance", "[compare][metrics]") {
  MetricsSpec m;
  const std::vector<float> ref = {3, 4}, x = {3, 4}, x_var = {0.5f, 0.5f};
  const Metrics e = compute_metrics(x, &x_var, ref, nullptr, make_region("image", 2, 1, m), m);
  CHECK(e.rel_rms == 0);
  CHECK(e.noise_floor == 0);
  CHECK(e.method_noise == Approx(1.0 / 5.0).epsilon(1e-7));  // sqrt(1) / 5
  CHECK_FALSE(e.above_noise);  // 0 > 0 is false
}

TEST_CASE("metrics: the Psi region leaves out the axis bins", "[compare][metrics]") {
  MetricsSpec m;
  // nr = 3 columns, nz = 2 rows; column 0 (r < dr) holds a spike.
  const std::vector<float> ref = {100, 1, 2, 100, 3, 4}, x = {0, 1, 2, 0, 3, 5};
  const Region r = make_region("psi", 3, 2, m);
  CHECK(r.description == "psi bins r >= dr (axis spike excluded)");
  CHECK(r.mask == std::vector<uint8_t>{0, 1, 1, 0, 1, 1});
  const Metrics e = compute_metrics(x, nullptr, ref, nullptr, r, m);
  CHECK(e.rel_rms == Approx(1 / std::sqrt(30.0)).epsilon(1e-12));
  CHECK(e.elements == 4);
  MetricsSpec all = m;
  all.psi_axis_bins = 0;
  const Region ra = make_region("psi", 3, 2, all);
  CHECK(ra.description == "all psi bins");
  CHECK(compute_metrics(x, nullptr, ref, nullptr, ra, all).rel_rms == Approx(std::sqrt(20001.0 / 20030.0)).epsilon(1e-12));
}

TEST_CASE("metrics: the relative error floor keeps near-zero reference elements from dominating", "[compare][metrics]") {
  MetricsSpec m;  // eps_floor = 0.01 * max |ref| = 0.1
  const std::vector<float> ref = {10, 0.001f}, x = {10, 0.002f};
  const Metrics e = compute_metrics(x, nullptr, ref, nullptr, make_region("image", 2, 1, m), m);
  CHECK(e.max_rel == Approx(0.001 / 0.1).epsilon(1e-4));
  m.floor_fraction = 1e-9;
  CHECK(compute_metrics(x, nullptr, ref, nullptr, make_region("image", 2, 1, m), m).max_rel == Approx(1.0).epsilon(1e-4));
}

TEST_CASE("metrics: a non-finite output is never reported as accurate", "[compare][metrics]") {
  MetricsSpec m;
  const std::vector<float> ref = {1, 2}, x = {1, NAN};
  const Metrics e = compute_metrics(x, nullptr, ref, nullptr, make_region("image", 2, 1, m), m);
  CHECK(std::isnan(e.rel_rms));
  CHECK(e.non_finite == 1);
  CHECK(e.above_noise);
}

TEST_CASE("metrics: percentile interpolates like numpy", "[compare][metrics]") {
  std::vector<double> v = {5, 1, 4, 2, 3};
  CHECK(percentile(v, 0.95) == Approx(4.8).epsilon(1e-12));
  CHECK(percentile(v, 0.5) == Approx(3.0).epsilon(1e-12));
  std::vector<double> one = {7};
  CHECK(percentile(one, 0.95) == 7);
}
