// False colour, colour bars and panels (core/util/preview.h). The digits are a
// 3x5 bitmap font of our own, drawn at an integer scale: enough for tick
// labels, no font library for a preview.
#include "core/util/preview.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bs {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr unsigned char kBackground = 24, kText = 230;

// Rows top to bottom, 3 bits each, the most significant bit on the left.
struct Glyph {
  char c;
  unsigned char rows[5];
};
constexpr Glyph kFont[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 2, 2}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'.', {0, 0, 0, 0, 2}}, {'-', {0, 0, 7, 0, 0}},
    {'+', {0, 2, 7, 2, 0}}, {'e', {2, 5, 7, 4, 3}},
};

const Glyph* glyph(char c) {
  for (const Glyph& g : kFont)
    if (g.c == c) return &g;
  return nullptr;
}

// Draws s with its top left at (x, y); pixels outside img are skipped.
void draw_text(Rgb8& img, int x, int y, const std::string& s, int scale) {
  for (char c : s) {
    if (const Glyph* g = glyph(c))
      for (int row = 0; row < 5; ++row)
        for (int col = 0; col < 3; ++col)
          if (g->rows[row] & (4 >> col))
            for (int dy = 0; dy < scale; ++dy)
              for (int dx = 0; dx < scale; ++dx) {
                const int px = x + col * scale + dx, py = y + row * scale + dy;
                if (px >= 0 && py >= 0 && px < img.width && py < img.height)
                  std::fill_n(img.at(px, py), 3, kText);
              }
    x += 4 * scale;
  }
}

void put(unsigned char* p, Colour c) {
  p[0] = static_cast<unsigned char>(std::lround(255 * std::clamp(c.r, 0.0, 1.0)));
  p[1] = static_cast<unsigned char>(std::lround(255 * std::clamp(c.g, 0.0, 1.0)));
  p[2] = static_cast<unsigned char>(std::lround(255 * std::clamp(c.b, 0.0, 1.0)));
}

Colour lerp(Colour a, Colour b, double u) {
  return {a.r + (b.r - a.r) * u, a.g + (b.g - a.g) * u, a.b + (b.b - a.b) * u};
}

double percentile99(std::vector<float> v) {
  if (v.empty()) return 0;
  const size_t k = static_cast<size_t>(0.99 * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// The bar's tick values, bottom (t = 0) to top.
std::vector<double> ticks(const Scale& s) {
  if (s.kind == Scale::Kind::signed_linear) return {-s.hi, 0.0, s.hi};
  if (s.kind == Scale::Kind::grey) return {0.0, s.hi / 4, s.hi / 2, s.hi};
  const int k0 = static_cast<int>(std::ceil(std::log10(s.lo) - 1e-9));
  const int k1 = static_cast<int>(std::floor(std::log10(s.hi) + 1e-9));
  if (k1 - k0 < 1) return {s.lo, s.hi};
  const int stride = (k1 - k0) / 6 + 1;  // at most 7 labels
  std::vector<double> t;
  for (int k = k0; k <= k1; k += stride) t.push_back(std::pow(10.0, k));
  return t;
}

}  // namespace

Rgb8::Rgb8(int w, int h, unsigned char fill)
    : width(w), height(h), px(static_cast<size_t>(w) * static_cast<size_t>(h) * 3, fill) {
  if (w <= 0 || h <= 0) throw std::invalid_argument(fmt::format("empty preview ({} x {})", w, h));
}

Colour cubehelix(double t) {
  t = std::clamp(t, 0.0, 1.0);
  // Green's parameters: start colour 0.5 (purple), -1.5 rotations, hue 1.
  const double phi = 2 * kPi * (0.5 / 3 - 1.5 * t);
  const double a = t * (1 - t) / 2;
  const double c = std::cos(phi), s = std::sin(phi);
  return {t + a * (-0.14861 * c + 1.78277 * s), t + a * (-0.29227 * c - 0.90649 * s), t + a * (1.97294 * c)};
}

Colour diverging(double t) {
  const Colour blue{0.20, 0.33, 0.78}, grey{0.87, 0.87, 0.87}, red{0.75, 0.10, 0.12};
  t = std::clamp(t, 0.0, 1.0);
  return t < 0.5 ? lerp(blue, grey, 2 * t) : lerp(grey, red, 2 * t - 1);
}

// The weights cubehelix is built on (Green 2011), so its luminance is t.
double luma(Colour c) { return 0.30 * c.r + 0.59 * c.g + 0.11 * c.b; }

namespace {
double srgb_encode(double x) { return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055; }
double srgb_decode(double t) { return t <= 0.04045 ? t / 12.92 : std::pow((t + 0.055) / 1.055, 2.4); }
}  // namespace

double Scale::t_of(double v) const {
  if (!std::isfinite(v)) return std::nan("");
  if (kind == Kind::grey) return srgb_encode(std::clamp(v / hi, 0.0, 1.0));
  if (kind == Kind::signed_linear) return std::clamp((v / hi + 1) / 2, 0.0, 1.0);
  if (v <= lo) return 0;
  return std::clamp(std::log10(v / lo) / std::log10(hi / lo), 0.0, 1.0);
}

double Scale::value_at(double t) const {
  if (kind == Kind::signed_linear) return (2 * t - 1) * hi;
  if (kind == Kind::grey) return hi * srgb_decode(t);
  return lo * std::pow(hi / lo, t);
}

Colour Scale::colour(double t) const {
  switch (kind) {
    case Kind::log: return cubehelix(t);
    case Kind::signed_linear: return diverging(t);
    case Kind::grey: break;
  }
  return {t, t, t};
}

Scale log_scale_of(const std::vector<float>& v, double decades) {
  std::vector<float> pos;
  for (float x : v)
    if (std::isfinite(x) && x > 0) pos.push_back(x);
  const double p = percentile99(std::move(pos));
  Scale s;
  s.kind = Scale::Kind::log;
  s.hi = p > 0 ? p / 0.9 : 1.0;
  s.lo = s.hi * std::pow(10.0, -decades);
  return s;
}

Scale grey_scale_of(const std::vector<float>& v) {
  Scale s = log_scale_of(v);
  s.kind = Scale::Kind::grey;
  s.lo = 0;
  return s;
}

Scale signed_scale_of(const std::vector<float>& v, const std::vector<float>& mask) {
  std::vector<float> mag;
  for (size_t i = 0; i < v.size(); ++i)
    if (std::isfinite(v[i]) && (mask.empty() || mask[i] != 0)) mag.push_back(std::abs(v[i]));
  const double p = percentile99(std::move(mag));
  Scale s;
  s.kind = Scale::Kind::signed_linear;
  s.hi = p > 0 ? p : 1.0;
  s.lo = -s.hi;
  return s;
}

Rgb8 false_colour(const std::vector<float>& v, int width, int height, const Scale& s) {
  if (v.size() != static_cast<size_t>(width) * static_cast<size_t>(height))
    throw std::invalid_argument("false_colour: the plane does not match the raster");
  Rgb8 img(width, height);
  for (size_t i = 0; i < v.size(); ++i) {
    const double t = s.t_of(v[i]);
    put(img.px.data() + 3 * i, std::isnan(t) ? Colour{1, 0, 1} : s.colour(t));
  }
  return img;
}

std::string tick_label(double v) {
  if (v == 0 || !std::isfinite(v)) return v == 0 ? "0" : fmt::format("{}", v);
  int e = static_cast<int>(std::floor(std::log10(std::abs(v))));
  if (e >= -2 && e <= 1) return fmt::format("{:.2g}", v);  // 0.01 .. 99
  double m = std::round(v / std::pow(10.0, e) * 10) / 10;
  if (std::abs(m) >= 10) m /= 10, ++e;  // 9.96 rounds to 10.0
  std::string ms = fmt::format("{:.1f}", m);
  if (ms.size() > 2 && ms.compare(ms.size() - 2, 2, ".0") == 0) ms.resize(ms.size() - 2);
  return fmt::format("{}e{}", ms, e);
}

Rgb8 with_colour_bar(const Rgb8& img, const Scale& s) {
  const int scale = img.height >= 160 ? 2 : 1;
  const int glyph_h = 5 * scale, char_w = 4 * scale;
  const std::vector<double> tv = ticks(s);
  size_t chars = 0;
  for (double t : tv) chars = std::max(chars, tick_label(t).size());
  const int gap = 4 * scale, bar_w = 6 * scale, tick_w = 2 * scale;
  const int height = std::max(img.height, static_cast<int>(tv.size()) * (glyph_h + 3) + glyph_h);
  const int width = img.width + gap + bar_w + tick_w + scale + static_cast<int>(chars) * char_w;
  Rgb8 out(width, height, kBackground);
  for (int y = 0; y < img.height; ++y) std::copy_n(img.px.data() + 3 * static_cast<size_t>(y) * img.width, 3 * img.width, out.at(0, y));
  // The bar spans [top, bottom], inset by half a glyph so end labels fit.
  const int top = glyph_h / 2, bottom = height - 1 - glyph_h / 2, x0 = img.width + gap;
  for (int y = top; y <= bottom; ++y) {
    const Colour c = s.colour(static_cast<double>(bottom - y) / std::max(1, bottom - top));
    for (int x = x0; x < x0 + bar_w; ++x) put(out.at(x, y), c);
  }
  for (double v : tv) {
    const int y = bottom - static_cast<int>(std::lround(s.t_of(v) * (bottom - top)));
    for (int x = x0 + bar_w; x < x0 + bar_w + tick_w; ++x) std::fill_n(out.at(x, y), 3, kText);
    draw_text(out, x0 + bar_w + tick_w + scale, y - glyph_h / 2, tick_label(v), scale);
  }
  return out;
}

Rgb8 side_by_side(const std::vector<Rgb8>& panels) {
  if (panels.empty()) throw std::invalid_argument("side_by_side: no panels");
  const int gap = 6;
  int width = -gap, height = 0;
  for (const Rgb8& p : panels) width += p.width + gap, height = std::max(height, p.height);
  Rgb8 out(width, height, kBackground);
  int x = 0;
  for (const Rgb8& p : panels) {
    for (int y = 0; y < p.height; ++y) std::copy_n(p.px.data() + 3 * static_cast<size_t>(y) * p.width, 3 * p.width, out.at(x, y));
    x += p.width + gap;
  }
  return out;
}

}  // namespace bs
