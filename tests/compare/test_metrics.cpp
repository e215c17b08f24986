// Metrics against values computed by hand on tiny images.
#include <catch2/catch.hpp>

#include <cmath>

#include "compare/metrics.h"

using namespace bs::cmp;

TEST_CASE("metrics: relative RMS, max, p95 and noise floor of a 2x2 image by hand", "[compare][metrics]") {
  MetricsSpec m;  // floor_fraction 0.01, factor 3
  const std::vector<float> ref = {1, 2, 3, 4}, x = {1, 2, 3, 5};
  const std::vector<float> ref_var = {0.01f, 0.04f, 0.09f, 0.16f};
  const Region r = make_region(OutputKind::Image, 2, 2, m);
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
  const Metrics e = compute_metrics(x, &x_var, ref, nullptr, make_region(OutputKind::Image, 2, 1, m), m);
  CHECK(e.rel_rms == 0);
  CHECK(e.noise_floor == 0);
  CHECK(e.method_noise == Approx(1.0 / 5.0).epsilon(1e-7));  // sqrt(1) / 5
  CHECK_FALSE(e.above_noise);  // 0 > 0 is false
}

TEST_CASE("metrics: the Psi region leaves out the axis bins", "[compare][metrics]") {
  MetricsSpec m;
  // nr = 3 columns, nz = 2 rows; column 0 (r < dr) holds a spike.
  const std::vector<float> ref = {100, 1, 2, 100, 3, 4}, x = {0, 1, 2, 0, 3, 5};
  const Region r = make_region(OutputKind::Psi, 3, 2, m, 0.1);  // dr = the default psi_axis_radius
  CHECK(r.description == "psi bins r >= 0.1 (axis spike excluded: psi_axis_radius 0.1)");
  CHECK(r.mask == std::vector<uint8_t>{0, 1, 1, 0, 1, 1});
  const Metrics e = compute_metrics(x, nullptr, ref, nullptr, r, m);
  CHECK(e.rel_rms == Approx(1 / std::sqrt(30.0)).epsilon(1e-12));
  CHECK(e.elements == 4);
  MetricsSpec all = m;
  all.psi_axis_bins = 0;
  const Region ra = make_region(OutputKind::Psi, 3, 2, all);
  CHECK(ra.description == "all psi bins");
  CHECK(compute_metrics(x, nullptr, ref, nullptr, ra, all).rel_rms == Approx(std::sqrt(20001.0 / 20030.0)).epsilon(1e-12));
  all.psi_axis_bins = 1;
  CHECK(make_region(OutputKind::Psi, 3, 2, all, 0.1).description == "psi bins r >= dr (axis spike excluded)");
  CHECK(make_region(OutputKind::Psi, 3, 2, all, 0.1).mask == r.mask);
}

TEST_CASE("metrics: the Psi axis radius leaves out the same disc on every grid", "[compare][metrics]") {
  MetricsSpec m;
  m.psi_axis_radius = 0.2;
  // Columns left out: those whose inner edge j dr lies inside r = 0.2; a
  // column straddling the radius is left out too, so the region is never
  // closer to the axis than the radius.
  const auto left_out = [&](int nr, double dr) {
    const Region g = make_region(OutputKind::Psi, nr, 1, m, dr);
    int n = 0;
    while (n < nr && !g.mask[static_cast<size_t>(n)]) ++n;
    for (int j = n; j < nr; ++j) CHECK(g.mask[static_cast<size_t>(j)] == 1);
    return n;
  };
  CHECK(left_out(8, 0.2) == 1);
  CHECK(left_out(16, 0.1) == 2);
  CHECK(left_out(32, 0.05) == 4);
  CHECK(left_out(64, 0.025) == 8);
  CHECK(left_out(10, 0.16) == 2);  // straddles: region r >= 0.32
  CHECK(make_region(OutputKind::Psi, 10, 1, m, 0.16).description == "psi bins r >= 0.32 (axis spike excluded: psi_axis_radius 0.2)");
  CHECK(left_out(3, 1.0) == 1);
  CHECK(left_out(3, 0.01) == 3);  // the whole grid lies inside the radius
  // Without a grid (a hand-made file) the rule falls back to one axis bin, and says so.
  CHECK(left_out(4, 0) == 1);
  CHECK(make_region(OutputKind::Psi, 4, 1, m, 0).description.find("records no grid") != std::string::npos);
  m.psi_axis_radius = 0;
  CHECK(left_out(4, 0.1) == 0);
  CHECK(make_region(OutputKind::Psi, 4, 1, m, 0.1).description == "all psi bins");
}

TEST_CASE("metrics: the relative error floor keeps near-zero reference elements from dominating", "[compare][metrics]") {
  MetricsSpec m;  // eps_floor = 0.01 * max |ref| = 0.1
  const std::vector<float> ref = {10, 0.001f}, x = {10, 0.002f};
  const Metrics e = compute_metrics(x, nullptr, ref, nullptr, make_region(OutputKind::Image, 2, 1, m), m);
  CHECK(e.max_rel == Approx(0.001 / 0.1).epsilon(1e-4));
  m.floor_fraction = 1e-9;
  CHECK(compute_metrics(x, nullptr, ref, nullptr, make_region(OutputKind::Image, 2, 1, m), m).max_rel == Approx(1.0).epsilon(1e-4));
}

TEST_CASE("metrics: a non-finite output is never reported as accurate", "[compare][metrics]") {
  MetricsSpec m;
  const std::vector<float> ref = {1, 2}, x = {1, NAN};
  const Metrics e = compute_metrics(x, nullptr, ref, nullptr, make_region(OutputKind::Image, 2, 1, m), m);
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

TEST_CASE("metrics: relMSE is the mean per-element relative squared error, with the noise out of its numerator",
          "[compare][metrics]") {
  MetricsSpec m;
  m.floor_fraction = 0.5;  // eps_floor = 0.5 * max |ref| = 2
  const std::vector<float> ref = {1, 4}, x = {2, 2}, vx = {0.5f, 0.25f}, vr = {0.25f, 1};
  const Region g = make_region(OutputKind::Image, 2, 1, m);
  const Metrics e = compute_metrics(x, &vx, ref, &vr, g, m);
  // (1 / (1 + 4) + 4 / (16 + 4)) / 2 and ((1 - 0.75) / 5 + (4 - 1.25) / 20) / 2.
  CHECK(e.rel_mse == Approx(0.2).epsilon(1e-12));
  CHECK(e.rel_mse_bias == Approx((0.25 / 5 + 2.75 / 20) / 2).epsilon(1e-12));
  // Without variances the two agree; an exact method scores 0.
  const Metrics n = compute_metrics(x, nullptr, ref, nullptr, g, m);
  CHECK(n.rel_mse_bias == Approx(n.rel_mse).epsilon(1e-12));
  CHECK(compute_metrics(ref, nullptr, ref, nullptr, g, m).rel_mse == 0);
}

TEST_CASE("metrics: image FLIP is 0 for equal images, grows with the error, and is undefined where HDR-FLIP is",
          "[compare][metrics][flip]") {
  const int w = 24, h = 16;
  std::vector<float> ref(w * h), near = ref, far = ref;
  for (int i = 0; i < w * h; ++i) {
    ref[i] = 0.1f + static_cast<float>(i % w) / w;  // a ramp across the image
    near[i] = ref[i] * (i % 2 ? 1.05f : 0.95f);
    far[i] = ref[i] * (i % 2 ? 1.5f : 0.5f);
  }
  CHECK(image_flip(ref, ref, w, h) == 0);
  const double fn = image_flip(near, ref, w, h), ff = image_flip(far, ref, w, h);
  CHECK(fn > 0);
  CHECK(ff > fn);
  CHECK(ff <= 1);
  CHECK(fn == flip_hdr(ref.data(), near.data(), w, h, 1).mean);
  std::vector<float> neg = near, black(w * h, 0.0f);
  neg[5] = -1e-3f;
  CHECK(std::isnan(image_flip(neg, ref, w, h)));  // negative radiance: no FLIP (flip_hdr refuses it)
  CHECK(std::isnan(image_flip(near, black, w, h)));  // no exposure range
  neg[5] = std::nanf("");
  CHECK(std::isnan(image_flip(neg, ref, w, h)));
  CHECK_FALSE(image_flip_map(neg, ref, w, h).has_value());
  const auto m = image_flip_map(far, ref, w, h);
  REQUIRE(m.has_value());
  CHECK(m->map.size() == static_cast<size_t>(w * h));
  CHECK_THROWS(image_flip(near, ref, w, h - 1));
}
