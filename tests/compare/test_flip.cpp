// FLIP (compare/flip.h): properties, closed-form cases and refusals. The
// agreement with the reference implementation is tests/python/test_flip_reference.py.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "compare/flip.h"
#include "core/util/error.h"
#include "core/util/parallel.h"

using namespace bs::cmp;

namespace {

constexpr int W = 40, H = 30;

// A smooth blob over a floor, times log-normal texture: dynamic range ~2^10.
std::vector<float> hdr_image(uint32_t seed, int channels = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0, 1.5f);
  std::vector<float> img(static_cast<size_t>(W) * H * channels);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < channels; ++c)
        img[(static_cast<size_t>(y) * W + x) * channels + c] =
            (0.05f + 4 * std::exp(-((x - 15.0f) * (x - 15.0f) + (y - 12.0f) * (y - 12.0f)) / 60)) * std::exp(n(rng));
  return img;
}

std::vector<float> with_noise(std::vector<float> img, float amplitude, uint32_t seed, float max_value = 1e30f) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0, 1);
  for (float& v : img) v = std::clamp(v * (1 + amplitude * n(rng)), 0.0f, max_value);
  return img;
}

std::vector<float> ldr_image(uint32_t seed, int channels = 1) {
  std::vector<float> img = hdr_image(seed, channels);
  for (float& v : img) v = v / (1 + v);  // into [0,1)
  return img;
}

std::vector<float> grey_to_rgb(const std::vector<float>& g) {
  std::vector<float> rgb(g.size() * 3);
  for (size_t i = 0; i < g.size(); ++i) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g[i];
  return rgb;
}

double map_mean(const FlipResult& r) {
  double s = 0;
  for (float v : r.map) s += v;
  return s / static_cast<double>(r.map.size());
}

// CIELAB of linear sRGB with the Hunt adjustment, in double from the
// standard sRGB -> XYZ matrix (independent of flip.cpp's derivation).
struct LabD {
  double L, a, b;
};
LabD hunt_lab_d(double r, double g, double b) {
  const double X = 0.4124 * r + 0.3576 * g + 0.1805 * b, Y = 0.2126 * r + 0.7152 * g + 0.0722 * b,
               Z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
  const auto f = [](double t) { return t > std::pow(6.0 / 29, 3) ? std::cbrt(t) : t / (3 * std::pow(6.0 / 29, 2)) + 4.0 / 29; };
  const double fx = f(X / 0.9505), fy = f(Y), fz = f(Z / 1.0890);
  const double L = 116 * fy - 16;
  return {L, L / 100 * 500 * (fx - fy), L / 100 * 200 * (fy - fz)};
}
double hyab_d(const LabD& p, const LabD& q) { return std::fabs(p.L - q.L) + std::hypot(p.a - q.a, p.b - q.b); }

}  // namespace

TEST_CASE("flip: identical images give exactly 0, LDR and HDR, grey and RGB", "[compare][flip]") {
  for (int c : {1, 3}) {
    const std::vector<float> h = hdr_image(1, c), l = ldr_image(2, c);
    const FlipResult rh = flip_hdr(h.data(), h.data(), W, H, c);
    const FlipResult rl = flip_ldr(l.data(), l.data(), W, H, c);
    CHECK(rh.mean == 0);
    CHECK(rl.mean == 0);
    for (size_t i = 0; i < rh.map.size(); ++i) REQUIRE((rh.map[i] == 0 && rl.map[i] == 0));
    CHECK(rh.exposures >= 2);
  }
}

TEST_CASE("flip: values in [0,1], the mean is the map's mean, more noise scores higher", "[compare][flip]") {
  const std::vector<float> ref = hdr_image(3);
  double previous = 0;
  for (float amplitude : {0.02f, 0.1f, 0.5f, 2.0f}) {
    const std::vector<float> test = with_noise(ref, amplitude, 4);
    const FlipResult r = flip_hdr(ref.data(), test.data(), W, H, 1);
    for (float v : r.map) REQUIRE((v >= 0 && v <= 1));
    CHECK(r.mean == Approx(map_mean(r)).epsilon(1e-12));
    CHECK(r.mean > previous);
    previous = r.mean;
  }
  // Extremes: black against white, and a huge dynamic range against black.
  std::vector<float> black(W * H, 0.0f), white(W * H, 1.0f), wild = hdr_image(5);
  for (float& v : wild) v = std::pow(v, 6.0f);  // ~2^60 of range
  const FlipResult bw = flip_ldr(black.data(), white.data(), W, H, 1);
  for (float v : bw.map) REQUIRE((v >= 0 && v <= 1));
  const FlipResult wb = flip_hdr(wild.data(), black.data(), W, H, 1);
  for (float v : wb.map) REQUIRE((v >= 0 && v <= 1));
  CHECK(wb.exposures >= 20);
}

TEST_CASE("flip: uniform black against uniform grey levels matches the closed form", "[compare][flip]") {
  // No features (uniform), filters sum to 1: the error is the compressed
  // colour error of the two lightnesses, HyAB = |L1 - L2| for greys.
  const double cmax = std::pow(hyab_d(hunt_lab_d(0, 1, 0), hunt_lab_d(0, 0, 1)), 0.7);
  for (double level : {0.002, 0.05, 0.3, 1.0}) {
    std::vector<float> a(W * H, 0.0f), b(W * H, static_cast<float>(level));
    const double d = std::pow(hunt_lab_d(level, level, level).L, 0.7);
    const double expected = d < 0.4 * cmax ? d * 0.95 / (0.4 * cmax) : 0.95 + (d - 0.4 * cmax) / (0.6 * cmax) * 0.05;
    for (int c : {1, 3}) {
      const std::vector<float> ac = c == 1 ? a : grey_to_rgb(a), bc = c == 1 ? b : grey_to_rgb(b);
      const FlipResult r = flip_ldr(ac.data(), bc.data(), W, H, c);
      // 5e-4: the 4-digit matrix here against flip.cpp's derived one moves L
      // by ~1e-4 relative (seen: 7e-5); a uniform image has no feature term.
      CHECK(r.mean == Approx(expected).epsilon(5e-4));
    }
  }
}

TEST_CASE("flip: LDR-FLIP is symmetric, HDR-FLIP at given exposures too", "[compare][flip]") {
  for (int c : {1, 3}) {
    const std::vector<float> a = ldr_image(6, c), b = with_noise(a, 0.3f, 7, 1.0f);
    const FlipResult ab = flip_ldr(a.data(), b.data(), W, H, c), ba = flip_ldr(b.data(), a.data(), W, H, c);
    CHECK(ab.mean > 0.01);
    CHECK(ab.map == ba.map);  // HyAB and the feature difference are symmetric in every float operation
    const std::vector<float> ha = hdr_image(8, c), hb = with_noise(ha, 0.3f, 9);
    FlipOptions o;
    o.start_exposure = -4;
    o.stop_exposure = 3;
    CHECK(flip_hdr(ha.data(), hb.data(), W, H, c, o).map == flip_hdr(hb.data(), ha.data(), W, H, c, o).map);
    // With the automatic range the reference sets the exposures: not symmetric in general.
    const FlipResult auto_ab = flip_hdr(ha.data(), hb.data(), W, H, c);
    CHECK(auto_ab.exposures == static_cast<int>(std::max(2.0, std::ceil(auto_ab.stop_exposure - auto_ab.start_exposure))));
  }
}

TEST_CASE("flip: bit-identical for 1 and 2 threads", "[compare][flip]") {
  const std::vector<float> a = hdr_image(10, 3), b = with_noise(a, 0.2f, 11);
  FlipResult one, two;
  {
    bs::ThreadLimit limit(1);
    one = flip_hdr(a.data(), b.data(), W, H, 3);
  }
  {
    bs::ThreadLimit limit(2);
    two = flip_hdr(a.data(), b.data(), W, H, 3);
  }
  CHECK(one.map == two.map);
  CHECK(one.mean == two.mean);
}

TEST_CASE("flip: a grey image gives the RGB answer with R = G = B", "[compare][flip]") {
  // The grey path skips the chromatic channels (zero up to rounding); the
  // difference is float rounding, amplified at most by the q_f = 1/2 power
  // of the feature term near 0: sqrt(1e-7) ~ 3e-4 (seen: 4e-6).
  const std::vector<float> a = hdr_image(12), b = with_noise(a, 0.2f, 13);
  const FlipResult g = flip_hdr(a.data(), b.data(), W, H, 1);
  const std::vector<float> ar = grey_to_rgb(a), br = grey_to_rgb(b);
  const FlipResult rgb = flip_hdr(ar.data(), br.data(), W, H, 3);
  CHECK(g.exposures == rgb.exposures);
  double worst = 0;
  for (size_t i = 0; i < g.map.size(); ++i) worst = std::max(worst, std::fabs(double(g.map[i]) - rgb.map[i]));
  CHECK(worst < 3e-4);
  CHECK(g.mean == Approx(rgb.mean).margin(1e-5));
}

TEST_CASE("flip: the automatic exposure range from the reference's maximum and median", "[compare][flip]") {
  // Tone mapper input that maps to 0.85, by bisection on the ACES fit.
  const auto aces = [](double x) { x *= 0.6; return x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14); };
  double lo = 0, hi = 100;
  for (int i = 0; i < 200; ++i) (aces(0.5 * (lo + hi)) < 0.85 ? lo : hi) = 0.5 * (lo + hi);
  const double x85 = 0.5 * (lo + hi);
  std::vector<float> img(W * H);
  for (size_t i = 0; i < img.size(); ++i) img[i] = 0.01f * static_cast<float>(i % 97 + 1);  // max 0.97
  std::vector<float> sorted = img;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  const FlipResult r = flip_hdr(img.data(), img.data(), W, H, 1);
  CHECK(r.start_exposure == Approx(std::log2(x85 / 0.97)).margin(1e-5));
  CHECK(r.stop_exposure == Approx(std::log2(x85 / median)).margin(1e-5));
  // More than half black: the median of the lit pixels sets the stop.
  std::vector<float> dark(W * H, 0.0f);
  for (size_t i = 0; i < dark.size() / 4; ++i) dark[i] = 1 + static_cast<float>(i % 3);  // 1, 2, 3 in equal parts
  const FlipResult d = flip_hdr(dark.data(), dark.data(), W, H, 1);
  CHECK(std::isfinite(d.stop_exposure));
  CHECK(d.stop_exposure == Approx(std::log2(x85 / 2)).margin(1e-5));
  // Given exposures are used as given.
  FlipOptions o;
  o.start_exposure = -1.5;
  o.stop_exposure = 2.5;
  o.exposures = 5;
  const FlipResult g = flip_hdr(img.data(), img.data(), W, H, 1, o);
  CHECK(g.start_exposure == -1.5);
  CHECK(g.stop_exposure == 2.5);
  CHECK(g.exposures == 5);
}

TEST_CASE("flip: bad input is refused with InputError, never NaN", "[compare][flip]") {
  const std::vector<float> good = hdr_image(14);
  for (float bad : {std::nanf(""), INFINITY, -1e-3f}) {
    std::vector<float> img = good;
    img[7] = bad;
    CHECK_THROWS_AS(flip_hdr(img.data(), good.data(), W, H, 1), bs::InputError);
    CHECK_THROWS_AS(flip_hdr(good.data(), img.data(), W, H, 1), bs::InputError);
  }
  std::vector<float> above = ldr_image(15);
  above[3] = 1.5f;
  CHECK_THROWS_AS(flip_ldr(above.data(), above.data(), W, H, 1), bs::InputError);
  CHECK_THROWS_AS(flip_hdr(good.data(), good.data(), W, H, 2), bs::InputError);
  CHECK_THROWS_AS(flip_hdr(good.data(), good.data(), 0, H, 1), bs::InputError);
  CHECK_THROWS_AS(flip_hdr(nullptr, good.data(), W, H, 1), bs::InputError);
  FlipOptions o;
  o.pixels_per_degree = 0;
  CHECK_THROWS_AS(flip_hdr(good.data(), good.data(), W, H, 1, o), bs::InputError);
  o = {};
  o.start_exposure = 3;
  o.stop_exposure = 1;
  CHECK_THROWS_AS(flip_hdr(good.data(), good.data(), W, H, 1, o), bs::InputError);
  o = {};
  o.exposures = 1;
  CHECK_THROWS_AS(flip_hdr(good.data(), good.data(), W, H, 1, o), bs::InputError);
  const std::vector<float> black(W * H, 0.0f);
  CHECK_THROWS_AS(flip_hdr(black.data(), good.data(), W, H, 1), bs::InputError);
  o = {};
  o.start_exposure = 0;
  o.stop_exposure = 1;
  CHECK(flip_hdr(black.data(), good.data(), W, H, 1, o).mean > 0);  // black is fine at given exposures
}
