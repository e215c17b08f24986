// The previews people look at (core/util/preview.h): colour maps that keep their
// luminance order, scales that invert, bars that show what they say, PNGs
// that decode to what was drawn.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/util/image.h"
#include "core/util/image_png.h"
#include "core/util/preview.h"
#include "support/png_read.h"

using namespace bs;

namespace {
unsigned char byte_of(double c) { return static_cast<unsigned char>(std::lround(255 * std::clamp(c, 0.0, 1.0))); }
bool pixel_is(const Rgb8& img, int x, int y, Colour c) {
  const unsigned char* p = img.px.data() + 3 * (static_cast<size_t>(y) * img.width + x);
  return p[0] == byte_of(c.r) && p[1] == byte_of(c.g) && p[2] == byte_of(c.b);
}
}  // namespace

TEST_CASE("cubehelix runs from black to white with its luminance rising", "[preview]") {
  const Colour b = cubehelix(0), w = cubehelix(1);
  CHECK(b.r == 0);
  CHECK(b.g == 0);
  CHECK(b.b == 0);
  CHECK(w.r == Approx(1));
  CHECK(w.g == Approx(1));
  CHECK(w.b == Approx(1));
  // Green's construction: the helix's offsets have zero luminance, so luma = t
  // wherever no component clips; clipping may only flatten it, never reverse it.
  double prev = -1;
  int clipped = 0;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i / 1000.0;
    const Colour c = cubehelix(t);
    const bool clip = c.r < 0 || c.r > 1 || c.g < 0 || c.g > 1 || c.b < 0 || c.b > 1;
    const Colour k{std::clamp(c.r, 0.0, 1.0), std::clamp(c.g, 0.0, 1.0), std::clamp(c.b, 0.0, 1.0)};
    INFO("t = " << t);
    if (!clip) CHECK(luma(c) == Approx(t).margin(2e-5));
    clipped += clip;
    CHECK(luma(k) >= prev - 1e-4);
    prev = luma(k);
  }
  CHECK(clipped < 200);  // the default helix stays mostly inside the gamut
}

TEST_CASE("the diverging map is grey at zero, blue below, red above, darker away from zero", "[preview]") {
  const Colour mid = diverging(0.5);
  CHECK(mid.r == Approx(mid.g));
  CHECK(mid.g == Approx(mid.b));
  double prev = luma(diverging(0));
  for (int i = 1; i <= 100; ++i) {
    const double t = 0.5 * i / 100;
    CHECK(luma(diverging(t)) > prev);  // rising towards zero error
    prev = luma(diverging(t));
    const Colour lo = diverging(0.5 - t), hi = diverging(0.5 + t);
    CHECK(lo.b > lo.r);
    CHECK(hi.r > hi.b);
  }
}

TEST_CASE("scales map their ends to 0 and 1 and invert", "[preview]") {
  Scale log;
  log.lo = 1e-4;
  log.hi = 1e-1;
  CHECK(log.t_of(1e-1) == Approx(1));
  CHECK(log.t_of(1e-4) == 0);
  CHECK(log.t_of(-3) == 0);
  CHECK(log.t_of(std::sqrt(1e-4 * 1e-1)) == Approx(0.5));
  CHECK(log.t_of(5) == 1);
  CHECK(std::isnan(log.t_of(std::nan(""))));
  Scale sg;
  sg.kind = Scale::Kind::signed_linear;
  sg.hi = 2;
  sg.lo = -2;
  CHECK(sg.t_of(0) == Approx(0.5));
  CHECK(sg.t_of(-2) == 0);
  CHECK(sg.t_of(1) == Approx(0.75));
  for (const Scale& s : {log, sg})
    for (double t : {0.0, 0.1, 0.37, 0.5, 0.99, 1.0}) CHECK(s.t_of(s.value_at(t)) == Approx(t).margin(1e-12));
}

TEST_CASE("data scales: the 99th percentile at 0.9, the error's at the bar's end", "[preview]") {
  std::vector<float> v(1001);
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(i);  // 0 is left out: not positive
  const Scale s = log_scale_of(v, 2);
  CHECK(s.hi == Approx(990.0 / 0.9));  // 1 .. 1000 sorted: index floor(0.99 * 999) = 989
  CHECK(s.lo == Approx(s.hi / 100));
  std::vector<float> e(v.size()), mask(v.size(), 0.0f);
  for (size_t i = 0; i < e.size(); ++i) e[i] = (i % 2 ? -1.0f : 1.0f) * static_cast<float>(i);
  for (size_t i = 0; i < 101; ++i) mask[i] = 1;  // only |e| <= 100 is scored
  CHECK(signed_scale_of(e, mask).hi == Approx(99));
  CHECK(signed_scale_of(std::vector<float>(7, 0.0f)).hi == 1);  // all zero: a usable range
}

TEST_CASE("tick labels are short and say the value", "[preview]") {
  CHECK(tick_label(0) == "0");
  CHECK(tick_label(1e-3) == "1e-3");
  CHECK(tick_label(2.5e-4) == "2.5e-4");
  CHECK(tick_label(-1.5e-3) == "-1.5e-3");
  CHECK(tick_label(9.96e-5) == "1e-4");
  CHECK(tick_label(0.5) == "0.5");
  CHECK(tick_label(25) == "25");
  CHECK(tick_label(100) == "1e2");
  for (double v : {3.7e-7, 0.042, 0.5, 7.0, 12.0, 4.4e5, -8.1e-3}) CHECK(std::stod(tick_label(v)) == Approx(v).epsilon(0.06));
}

TEST_CASE("false colour draws each value's colour and non-finite values magenta", "[preview]") {
  Scale s;
  s.lo = 1;
  s.hi = 100;
  const std::vector<float> v{1, 10, 100, std::nanf(""), INFINITY, 0};
  const Rgb8 img = false_colour(v, 3, 2, s);
  CHECK(pixel_is(img, 0, 0, cubehelix(0)));
  CHECK(pixel_is(img, 1, 0, cubehelix(0.5)));
  CHECK(pixel_is(img, 2, 0, cubehelix(1)));
  CHECK(pixel_is(img, 0, 1, {1, 0, 1}));
  CHECK(pixel_is(img, 1, 1, {1, 0, 1}));
  CHECK(pixel_is(img, 2, 1, cubehelix(0)));
  CHECK_THROWS(false_colour(v, 2, 2, s));
}

TEST_CASE("the colour bar runs from the scale's bottom to its top beside the untouched image", "[preview]") {
  Scale s;
  s.lo = 1e-3;
  s.hi = 1;
  std::vector<float> v(40 * 30);
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(1e-3 + i * 1e-3);
  const Rgb8 img = false_colour(v, 40, 30, s);
  const Rgb8 bar = with_colour_bar(img, s);
  REQUIRE(bar.width > img.width + 10);
  REQUIRE(bar.height >= img.height);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) CHECK(pixel_is(bar, x, y, s.colour(s.t_of(v[static_cast<size_t>(y) * 40 + x]))));
  // The bar's column: its top row is t = 1 and its bottom row t = 0, rising upwards.
  const int x = img.width + 4 + 1;
  int top = 0, bottom = bar.height - 1;
  while (!pixel_is(bar, x, top, cubehelix(1))) ++top;
  while (!pixel_is(bar, x, bottom, cubehelix(0))) --bottom;
  CHECK(top < 4);
  CHECK(bottom > bar.height - 5);
  // Four decades, four labels: text pixels in the label column.
  int text = 0;
  for (int yy = 0; yy < bar.height; ++yy)
    for (int xx = x + 8; xx < bar.width; ++xx) text += bar.px[3 * (static_cast<size_t>(yy) * bar.width + xx)] == 230;
  CHECK(text > 4 * 10);
}

TEST_CASE("previews decode to what was drawn; the grey preview with a bar keeps its pixels", "[preview]") {
  Image img(6, 4);
  auto& m = img.add_channel("medium");
  for (size_t i = 0; i < m.size(); ++i) m[i] = static_cast<float>(std::exp(0.5 * static_cast<double>(i)));
  const test::DecodedPng grey = test::decode_png(encode_png_preview(img, "medium", "g.png"));
  CHECK(grey.channels == 1);
  CHECK(grey.width == 6);
  const test::DecodedPng barred = test::decode_png(encode_png_preview(img, "medium", "b.png", {false, true}));
  CHECK(barred.channels == 3);
  CHECK(barred.width > 6);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x) {
      const int g = grey.px[static_cast<size_t>(y) * 6 + x];
      const unsigned char* p = &barred.px[3 * (static_cast<size_t>(y) * barred.width + x)];
      CHECK(std::abs(p[0] - g) <= 1);  // one tone curve; the two exposures' roundings may differ by 1
      CHECK(p[0] == p[1]);
      CHECK(p[1] == p[2]);
    }
  const Rgb8 fc = false_colour(m, 6, 4, log_scale_of(m));
  const test::DecodedPng d = test::decode_png(encode_png_rgb8(fc.width, fc.height, fc.px.data(), "f.png"));
  CHECK(d.px == fc.px);
  const test::DecodedPng side = test::decode_png([&] {
    const Rgb8 s2 = side_by_side({fc, fc});
    return encode_png_rgb8(s2.width, s2.height, s2.px.data(), "s.png");
  }());
  CHECK(side.width == 2 * 6 + 6);
}
