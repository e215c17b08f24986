// FLIP (compare/flip.h). The structure follows the two papers:
//   colour pipeline: linear RGB -> YCxCz, CSF filters, -> linear RGB clamped
//     to [0,1] -> CIELAB, Hunt-adjusted, HyAB distance ^ q_c, compressed;
//   feature pipeline: achromatic channel in [0,1], edge (first derivative of
//     a Gaussian) and point (second derivative) detectors;
//   per pixel: colour_error ^ (1 - feature_error);
//   HDR: tone map at exposures c_start..c_stop, maximum over exposures.
// All 2D filters are separable (the blue-yellow CSF, a sum of two Gaussians,
// as two separable filters added), so a pixel costs O(radius), not
// O(radius^2). Borders repeat the edge pixel.
//
// Arithmetic is float, like the reference implementation the tests compare
// against, and each pixel's sums run in one fixed order whatever the thread
// count. The exposure range is computed in float too, so the number of
// exposures (a ceil) agrees with the reference when the range is computed.
#include "flip.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "core/util/error.h"
#include "core/util/parallel.h"

namespace bs::cmp {
namespace {

// LDR-FLIP constants (paper, Sections 4-5).
constexpr float kQc = 0.7f;           // exponent on the HyAB colour distance
constexpr float kPc = 0.4f;           // compression starts at pc * (largest distance)
constexpr float kPt = 0.95f;          // ... where the error is pt
constexpr float kEdgeWidth = 0.082f;  // w, degrees: feature detector width (std dev = w/2)
constexpr float kQf = 0.5f;           // exponent on the feature difference (applied as sqrt)
static_assert(kQf == 0.5f, "ldr_map takes the feature difference to the power kQf with sqrt");

// Contrast sensitivity of each opponent channel as a sum of two Gaussians in
// the paper's form a sqrt(pi/b) exp(-pi^2 x^2 / b), x in degrees.
struct Csf {
  float a1, b1, a2, b2;
};
constexpr Csf kCsfAchromatic{1.0f, 0.0047f, 0.0f, 1e-5f};
constexpr Csf kCsfRedGreen{1.0f, 0.0053f, 0.0f, 1e-5f};
constexpr Csf kCsfBlueYellow{34.1f, 0.04f, 13.5f, 0.025f};

// ACES filmic fit (Narkowicz) with its 0.6 pre-exposure cancelled, as in
// HDR-FLIP: t(x) = (x^2 n2 + x n1) / (x^2 d2 + x d1 + d0).
constexpr float kToneN2 = 0.6f * 0.6f * 2.51f, kToneN1 = 0.6f * 0.03f;
constexpr float kToneD2 = 0.6f * 0.6f * 2.43f, kToneD1 = 0.6f * 0.59f, kToneD0 = 0.14f;
constexpr float kToneTarget = 0.85f;  // the brightest (start) / median (stop) value maps here
constexpr int kMaxExposures = 512;    // the automatic range of any float image needs < 300
constexpr double kMaxPixelsPerDegree = 1000;  // filter radius 136 px there

constexpr double kPi = 3.14159265358979323846;

// Linear sRGB <-> XYZ, derived from the sRGB primaries and the D65 white
// point (CIE 1931, five digits), and that white (Y = 1) for the
// normalisation in YCxCz and CIELAB.
struct ColorSpace {
  float to_xyz[3][3], from_xyz[3][3];
  float white[3], inv_white[3];
  float cmax;  // (largest HyAB distance, green vs blue) ^ q_c
};

struct Lab {
  float L, a, b;
};

ColorSpace make_color_space();

const ColorSpace& color_space() {
  static const ColorSpace cs = make_color_space();
  return cs;
}

inline void apply(const float m[3][3], float r, float g, float b, float out[3]) {
  for (int i = 0; i < 3; ++i) out[i] = m[i][0] * r + m[i][1] * g + m[i][2] * b;
}

inline float lab_f(float t) {
  constexpr float d = 6.0f / 29.0f;
  return t > d * d * d ? std::cbrt(t) : t * (1.0f / (3.0f * d * d)) + 4.0f / 29.0f;
}

// Linear RGB -> CIELAB with the Hunt adjustment (chroma scaled by L/100).
inline Lab hunt_lab(const ColorSpace& cs, float r, float g, float b) {
  float xyz[3];
  apply(cs.to_xyz, r, g, b, xyz);
  const float fx = lab_f(xyz[0] * cs.inv_white[0]), fy = lab_f(xyz[1] * cs.inv_white[1]),
              fz = lab_f(xyz[2] * cs.inv_white[2]);
  const float L = 116.0f * fy - 16.0f;
  return {L, 0.01f * L * (500.0f * (fx - fy)), 0.01f * L * (200.0f * (fy - fz))};
}

// HyAB: city-block in lightness, Euclidean in chroma (perceived better than
// Euclidean for large differences).
inline float hyab(const Lab& p, const Lab& q) {
  const float da = p.a - q.a, db = p.b - q.b;
  return std::fabs(p.L - q.L) + std::sqrt(da * da + db * db);
}

ColorSpace make_color_space() {
  const double prim[3][2] = {{0.64, 0.33}, {0.30, 0.60}, {0.15, 0.06}};
  const double wx = 0.31271, wy = 0.32902;
  double p[3][3];  // columns: XYZ of each primary with Y = 1
  for (int j = 0; j < 3; ++j) {
    const double x = prim[j][0], y = prim[j][1];
    p[0][j] = x / y;
    p[1][j] = 1;
    p[2][j] = (1 - x - y) / y;
  }
  const auto inverse = [](const double m[3][3], double out[3][3]) {
    const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                       m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                       m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const int a = (j + 1) % 3, b = (j + 2) % 3, c = (i + 1) % 3, d = (i + 2) % 3;
        out[i][j] = (m[a][c] * m[b][d] - m[a][d] * m[b][c]) / det;  // cofactor transposed
      }
  };
  double pinv[3][3];
  inverse(p, pinv);
  const double w[3] = {wx / wy, 1, (1 - wx - wy) / wy};
  double s[3], m[3][3], minv[3][3];
  for (int i = 0; i < 3; ++i) s[i] = pinv[i][0] * w[0] + pinv[i][1] * w[1] + pinv[i][2] * w[2];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m[i][j] = p[i][j] * s[j];  // scale each primary so R=G=B=1 is white
  inverse(m, minv);
  ColorSpace cs{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      cs.to_xyz[i][j] = static_cast<float>(m[i][j]);
      cs.from_xyz[i][j] = static_cast<float>(minv[i][j]);
    }
    cs.white[i] = static_cast<float>(m[i][0] + m[i][1] + m[i][2]);
    cs.inv_white[i] = static_cast<float>(1 / (m[i][0] + m[i][1] + m[i][2]));
  }
  cs.cmax = std::pow(hyab(hunt_lab(cs, 0, 1, 0), hunt_lab(cs, 0, 0, 1)), kQc);
  return cs;
}

// 1D kernels, 2r+1 taps, applied as correlation: out[x] = sum_k k[k] in[x+k-r].
struct Kernels {
  int spatial_r = 0, feature_r = 0;
  // CSFs: achromatic, red-green, and the blue-yellow's two Gaussians.
  std::vector<float> a, rg, by1, by2;
  // Features: Gaussian (sums to 1), its first and second derivatives (the
  // positive taps sum to 1 and the negative to -1, so a step of 1 gives 1).
  std::vector<float> g, dg, ddg;
};

Kernels make_kernels(double ppd) {
  Kernels k;
  const double b_max = std::max({kCsfAchromatic.b1, kCsfRedGreen.b1, kCsfBlueYellow.b1, kCsfBlueYellow.b2});
  // 3 standard deviations of the widest Gaussian (std dev sqrt(b / 2 pi^2) degrees).
  k.spatial_r = static_cast<int>(std::ceil(3 * std::sqrt(b_max / (2 * kPi * kPi)) * ppd));
  const int ns = 2 * k.spatial_r + 1;
  const float deg_per_px = static_cast<float>(1 / ppd), pi = static_cast<float>(kPi);
  const auto csf = [&](float x2, float a, float b) { return a * std::sqrt(pi / b) * std::exp(-pi * pi * x2 / b); };
  k.a.resize(ns), k.rg.resize(ns), k.by1.resize(ns), k.by2.resize(ns);
  float sa = 0, srg = 0, sb1 = 0, sb2 = 0;
  for (int i = 0; i < ns; ++i) {
    const float x = (i - k.spatial_r) * deg_per_px, x2 = x * x;
    sa += k.a[i] = csf(x2, kCsfAchromatic.a1, kCsfAchromatic.b1);  // a2 = 0: one Gaussian
    srg += k.rg[i] = csf(x2, kCsfRedGreen.a1, kCsfRedGreen.b1);
    // The 2D blue-yellow filter is G1(x)G1(y) + G2(x)G2(y); each 1D factor
    // carries the square root of its Gaussian's weight.
    sb1 += k.by1[i] = std::sqrt(csf(0, kCsfBlueYellow.a1, kCsfBlueYellow.b1)) * std::exp(-pi * pi * x2 / kCsfBlueYellow.b1);
    sb2 += k.by2[i] = std::sqrt(csf(0, kCsfBlueYellow.a2, kCsfBlueYellow.b2)) * std::exp(-pi * pi * x2 / kCsfBlueYellow.b2);
  }
  // Each 2D filter sums to 1: for blue-yellow the 2D sum is sb1^2 + sb2^2.
  const float nb = 1 / std::sqrt(sb1 * sb1 + sb2 * sb2);
  for (int i = 0; i < ns; ++i) k.a[i] /= sa, k.rg[i] /= srg, k.by1[i] *= nb, k.by2[i] *= nb;

  const float sd = 0.5f * kEdgeWidth * static_cast<float>(ppd);  // pixels
  k.feature_r = static_cast<int>(std::ceil(3 * sd));
  const int nf = 2 * k.feature_r + 1;
  k.g.resize(nf), k.dg.resize(nf), k.ddg.resize(nf);
  float sg = 0, d_pos = 0, d_neg = 0, dd_pos = 0, dd_neg = 0;
  for (int i = 0; i < nf; ++i) {
    const float x = static_cast<float>(i - k.feature_r);
    const float g = std::exp(-x * x / (2 * sd * sd));
    sg += k.g[i] = g;
    const float d = k.dg[i] = -x * g;
    (d > 0 ? d_pos : d_neg) += std::fabs(d);
    const float dd = k.ddg[i] = (x * x / (sd * sd) - 1) * g;
    (dd > 0 ? dd_pos : dd_neg) += std::fabs(dd);
  }
  for (int i = 0; i < nf; ++i) {
    k.g[i] /= sg;
    k.dg[i] /= k.dg[i] > 0 ? d_pos : d_neg;
    k.ddg[i] /= k.ddg[i] > 0 ? dd_pos : dd_neg;
  }
  return k;
}

// Every kernel is even (CSFs, Gaussian, second derivative) or odd (first
// derivative), so taps at +-j share one multiply:
//   out[x] = k[r] in[x] + sum_{j=1..r} k[r+j] (in[x+j] +- in[x-j]).
// (The first derivative's halves are normalised by sums taken in different
// orders, so they may differ in the last bit; the right half is used.)
// `at(j)` is the input shifted by j (rows, or row pointers for columns).
template <class At>
void filter_symmetric(const std::vector<float>& kernel, int w, At at, float* out) {
  const int r = static_cast<int>(kernel.size()) / 2;
  const bool odd = r > 0 && kernel[0] * kernel[2 * r] < 0;
  const float c0 = kernel[r];
  const float* p0 = at(0);
  for (int x = 0; x < w; ++x) out[x] = c0 * p0[x];
  for (int j = 1; j <= r; ++j) {
    const float c = kernel[r + j];
    const float *pp = at(j), *pm = at(-j);
    if (odd)
      for (int x = 0; x < w; ++x) out[x] += c * (pp[x] - pm[x]);
    else
      for (int x = 0; x < w; ++x) out[x] += c * (pp[x] + pm[x]);
  }
}

// Row filtering: pad the row with its edge values, then shift within the pad.
void pad_row(const float* row, int w, int r, std::vector<float>& pad) {
  pad.resize(static_cast<size_t>(w) + 2 * r);
  for (int i = 0; i < w + 2 * r; ++i) pad[i] = row[std::clamp(i - r, 0, w - 1)];
}
void filter_row(const std::vector<float>& pad, int pad_r, int w, const std::vector<float>& kernel, float* out) {
  const float* base = pad.data() + pad_r;
  filter_symmetric(kernel, w, [&](int j) { return base + j; }, out);
}

// Row y of the vertical filtering of a w x h plane, edge rows repeated.
void filter_column(const float* plane, int w, int h, int y, const std::vector<float>& kernel, float* out) {
  filter_symmetric(kernel, w, [&](int j) { return plane + static_cast<size_t>(std::clamp(y + j, 0, h - 1)) * w; }, out);
}

// Row-filtered planes of one image: CSF-filtered opponent channels and the
// feature detectors' first pass on the achromatic channel.
struct RowPass {
  std::vector<float> a, rg, by1, by2;  // rows filtered by the CSFs
  std::vector<float> dg, ddg, g;       // achromatic rows by the feature kernels
  void resize(size_t n, bool grey) {  // grey needs no chromatic planes
    for (auto* v : {&a, &dg, &ddg, &g}) v->resize(n);
    for (auto* v : {&rg, &by1, &by2}) v->resize(grey ? 0 : n);
  }
};

// The first (horizontal) pass for row y of a linear RGB image in [0,1]. A
// grey image (R = G = B) has no chroma, so its chromatic channels (zero up to
// rounding) are not filtered.
void row_pass(const ColorSpace& cs, const Kernels& k, const float* const rgb[3], bool grey, int w, int y, RowPass& out) {
  std::vector<float> Y(w), Cx(w), Cz(w), gray(w), pad;
  const size_t o = static_cast<size_t>(y) * w;
  for (int x = 0; x < w; ++x) {
    float xyz[3];
    apply(cs.to_xyz, rgb[0][o + x], rgb[1][o + x], rgb[2][o + x], xyz);
    const float nx = xyz[0] * cs.inv_white[0], ny = xyz[1] * cs.inv_white[1], nz = xyz[2] * cs.inv_white[2];
    Y[x] = 116.0f * ny - 16.0f;
    Cx[x] = 500.0f * (nx - ny);
    Cz[x] = 200.0f * (ny - nz);
    gray[x] = Y[x] * (1.0f / 116.0f) + 16.0f / 116.0f;  // the achromatic channel back in [0,1]
  }
  const int rs = k.spatial_r, rf = k.feature_r;
  pad_row(Y.data(), w, rs, pad);
  filter_row(pad, rs, w, k.a, out.a.data() + o);
  if (!grey) {
    pad_row(Cx.data(), w, rs, pad);
    filter_row(pad, rs, w, k.rg, out.rg.data() + o);
    pad_row(Cz.data(), w, rs, pad);
    filter_row(pad, rs, w, k.by1, out.by1.data() + o);
    filter_row(pad, rs, w, k.by2, out.by2.data() + o);
  }
  pad_row(gray.data(), w, rf, pad);
  filter_row(pad, rf, w, k.dg, out.dg.data() + o);
  filter_row(pad, rf, w, k.ddg, out.ddg.data() + o);
  filter_row(pad, rf, w, k.g, out.g.data() + o);
}

// Second (vertical) pass of row y: the filtered colour as Hunt-adjusted CIELAB
// and the edge and point magnitudes.
void column_pass(const ColorSpace& cs, const Kernels& k, const RowPass& in, bool grey, int w, int h, int y,
                 std::vector<Lab>& lab, std::vector<float>& edge, std::vector<float>& point) {
  std::vector<float> a(w), rg(w), by1(w), by2(w), dx(w), ddx(w), dy(w), ddy(w);
  filter_column(in.a.data(), w, h, y, k.a, a.data());
  if (!grey) {
    filter_column(in.rg.data(), w, h, y, k.rg, rg.data());
    filter_column(in.by1.data(), w, h, y, k.by1, by1.data());
    filter_column(in.by2.data(), w, h, y, k.by2, by2.data());
  }
  filter_column(in.dg.data(), w, h, y, k.g, dx.data());
  filter_column(in.ddg.data(), w, h, y, k.g, ddx.data());
  filter_column(in.g.data(), w, h, y, k.dg, dy.data());
  filter_column(in.g.data(), w, h, y, k.ddg, ddy.data());
  lab.resize(w), edge.resize(w), point.resize(w);
  for (int x = 0; x < w; ++x) {
    edge[x] = std::sqrt(dx[x] * dx[x] + dy[x] * dy[x]);
    point[x] = std::sqrt(ddx[x] * ddx[x] + ddy[x] * ddy[x]);
    if (grey) {  // grey stays grey through every step: only the lightness is left
      const float v = std::clamp((a[x] + 16.0f) / 116.0f, 0.0f, 1.0f);
      lab[x] = {116.0f * lab_f(v) - 16.0f, 0.0f, 0.0f};
      continue;
    }
    const float ny = (a[x] + 16.0f) / 116.0f;  // YCxCz -> XYZ -> linear RGB, clamped to the display's [0,1]
    const float X = (ny + rg[x] / 500.0f) * cs.white[0], Yv = ny * cs.white[1],
                Z = (ny - (by1[x] + by2[x]) / 200.0f) * cs.white[2];
    float rgb[3];
    apply(cs.from_xyz, X, Yv, Z, rgb);
    lab[x] = hunt_lab(cs, std::clamp(rgb[0], 0.0f, 1.0f), std::clamp(rgb[1], 0.0f, 1.0f), std::clamp(rgb[2], 0.0f, 1.0f));
  }
}

// LDR-FLIP of two linear RGB images in [0,1], planar; a grey image passes
// one plane three times.
// pr and pt are scratch, kept by the caller across the exposures of HDR-FLIP.
void ldr_map(const Kernels& k, const float* const ref[3], const float* const test[3], int w, int h, RowPass& pr,
             RowPass& pt, float* map) {
  const ColorSpace& cs = color_space();
  const size_t n = static_cast<size_t>(w) * h;
  const bool grey = ref[0] == ref[1] && ref[0] == ref[2] && test[0] == test[1] && test[0] == test[2];
  pr.resize(n, grey), pt.resize(n, grey);
  parallel_for(static_cast<size_t>(h), [&](size_t y) {
    row_pass(cs, k, ref, grey, w, static_cast<int>(y), pr);
    row_pass(cs, k, test, grey, w, static_cast<int>(y), pt);
  });
  const float pccmax = kPc * cs.cmax;
  const float inv_sqrt2 = 1.0f / std::sqrt(2.0f);
  parallel_for(static_cast<size_t>(h), [&](size_t yy) {
    const int y = static_cast<int>(yy);
    std::vector<Lab> lr, lt;
    std::vector<float> er, et, qr, qt;
    column_pass(cs, k, pr, grey, w, h, y, lr, er, qr);
    column_pass(cs, k, pt, grey, w, h, y, lt, et, qt);
    float* out = map + yy * w;
    for (int x = 0; x < w; ++x) {
      float dc = std::pow(hyab(lr[x], lt[x]), kQc);
      // Compress: [0, pc cmax] -> [0, pt] linearly, the rest to (pt, 1].
      dc = dc < pccmax ? dc * (kPt / pccmax) : kPt + (dc - pccmax) / (cs.cmax - pccmax) * (1.0f - kPt);
      const float df = std::sqrt(inv_sqrt2 * std::max(std::fabs(er[x] - et[x]), std::fabs(qr[x] - qt[x])));  // ^ kQf
      out[x] = std::pow(dc, 1.0f - df);
    }
  });
}

struct Planes {
  std::vector<float> c[3];
  int count = 0;  // 1 (grey) or 3
  const float* at(int i) const { return c[count == 1 ? 0 : i].data(); }
};

void check_common(const float* ref, const float* test, int w, int h, int channels, const FlipOptions& o) {
  if (!ref || !test) throw InputError("flip: null image");
  if (w < 1 || h < 1 || static_cast<long long>(w) * h > (1LL << 31) / 4)
    throw InputError("flip: image size " + std::to_string(w) + "x" + std::to_string(h) + " (allowed: at least 1x1, at most 2^29 pixels)");
  if (channels != 1 && channels != 3)
    throw InputError("flip: " + std::to_string(channels) + " channels (allowed: 1 = grey, 3 = interleaved RGB)");
  if (!(o.pixels_per_degree > 0 && o.pixels_per_degree <= kMaxPixelsPerDegree))
    throw InputError("flip: pixels_per_degree " + std::to_string(o.pixels_per_degree) + " (allowed: (0, 1000])");
}

// Interleaved input -> planes, refusing what FLIP has no meaning for.
Planes to_planes(const float* img, const char* which, int w, int h, int channels, bool ldr) {
  const float max_value = ldr ? 1.0f : std::numeric_limits<float>::infinity();
  Planes p;
  p.count = channels;
  const size_t n = static_cast<size_t>(w) * h;
  for (int c = 0; c < channels; ++c) p.c[c].resize(n);
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < channels; ++c) {
      const float v = img[i * channels + c];
      if (!std::isfinite(v) || v < 0 || v > max_value)
        throw InputError(std::string("flip: ") + which + " pixel (" + std::to_string(i % w) + ", " + std::to_string(i / w) +
                         ") channel " + std::to_string(c) + " is " + std::to_string(v) +
                         (ldr ? " (allowed: in [0,1] for LDR-FLIP)" : " (allowed: finite, >= 0)"));
      p.c[c][i] = v;
    }
  return p;
}

float srgb_decode(float v) { return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f); }

// The value the tone mapper maps to kToneTarget: the larger root of
// (n2 - T d2) x^2 + (n1 - T d1) x - T d0 = 0.
float tone_inverse_target() {
  const float a = kToneN2 - kToneTarget * kToneD2, b = kToneN1 - kToneTarget * kToneD1, c = -kToneTarget * kToneD0;
  const float m = -0.5f * (b / a);
  return m + std::sqrt(m * m - c / a);
}

// The paper's automatic range: the brightest reference pixel just reaches
// 0.85 at the start exposure, the median one at the stop exposure.
// Where more than half the reference is black the median is 0 and c_stop
// would be infinite (the reference implementation has no answer there); the
// median of the non-zero pixels is used instead.
void automatic_exposures(const Planes& ref, float& start, float& stop) {
  const size_t n = ref.c[0].size();
  std::vector<float> lum(n);
  float ymax = 0;
  for (size_t i = 0; i < n; ++i) {
    lum[i] = 0.2126f * ref.at(0)[i] + 0.7152f * ref.at(1)[i] + 0.0722f * ref.at(2)[i];  // Rec. 709 luminance
    ymax = std::max(ymax, lum[i]);
  }
  if (ymax <= 0) throw InputError("flip: the reference is black, so it has no automatic exposure range (give start and stop exposures)");
  std::nth_element(lum.begin(), lum.begin() + n / 2, lum.end());
  float ymed = lum[n / 2];
  if (ymed <= 0) {
    const auto first = std::partition(lum.begin(), lum.end(), [](float v) { return v <= 0; });
    const auto mid = first + (lum.end() - first) / 2;
    std::nth_element(first, mid, lum.end());
    ymed = *mid;
  }
  const float x = tone_inverse_target();
  start = std::log2(x / ymax);
  stop = std::log2(x / ymed);
}

}  // namespace

FlipResult flip_ldr(const float* reference, const float* test, int width, int height, int channels,
                    const FlipOptions& options) {
  check_common(reference, test, width, height, channels, options);
  Planes r = to_planes(reference, "reference", width, height, channels, true);
  Planes t = to_planes(test, "test", width, height, channels, true);
  if (options.srgb_encoded)
    for (Planes* p : {&r, &t})
      for (int c = 0; c < p->count; ++c)
        for (float& v : p->c[c]) v = srgb_decode(v);
  FlipResult res;
  res.map.resize(static_cast<size_t>(width) * height);
  const Kernels k = make_kernels(options.pixels_per_degree);
  const float* rp[3] = {r.at(0), r.at(1), r.at(2)};
  const float* tp[3] = {t.at(0), t.at(1), t.at(2)};
  RowPass pr, pt;
  ldr_map(k, rp, tp, width, height, pr, pt, res.map.data());
  double sum = 0;
  for (const float v : res.map) sum += v;
  res.mean = sum / static_cast<double>(res.map.size());
  return res;
}

FlipResult flip_hdr(const float* reference, const float* test, int width, int height, int channels,
                    const FlipOptions& options) {
  check_common(reference, test, width, height, channels, options);
  const Planes r = to_planes(reference, "reference", width, height, channels, false);
  const Planes t = to_planes(test, "test", width, height, channels, false);
  for (const auto& e : {options.start_exposure, options.stop_exposure})
    if (e && !std::isfinite(*e)) throw InputError("flip: exposure " + std::to_string(*e) + " (allowed: finite)");
  float start = 0, stop = 0;
  if (!options.start_exposure || !options.stop_exposure) automatic_exposures(r, start, stop);
  if (options.start_exposure) start = static_cast<float>(*options.start_exposure);
  if (options.stop_exposure) stop = static_cast<float>(*options.stop_exposure);
  if (start > stop)
    throw InputError("flip: start exposure " + std::to_string(start) + " above stop exposure " + std::to_string(stop));
  if (options.exposures != 0 && (options.exposures < 2 || options.exposures > kMaxExposures))
    throw InputError("flip: exposures " + std::to_string(options.exposures) + " (allowed: 0 = automatic, or 2..512)");
  const int count = options.exposures ? options.exposures : static_cast<int>(std::max(2.0f, std::ceil(stop - start)));
  if (count > kMaxExposures)
    throw InputError("flip: the exposure range " + std::to_string(start) + ".." + std::to_string(stop) + " needs " +
                     std::to_string(count) + " exposures (at most 512)");

  FlipResult res;
  const size_t n = static_cast<size_t>(width) * height;
  res.map.assign(n, 0.0f);
  res.start_exposure = start, res.stop_exposure = stop, res.exposures = count;
  const Kernels k = make_kernels(options.pixels_per_degree);
  const float step = (stop - start) / static_cast<float>(count - 1);
  Planes rl = r, tl = t;  // tone-mapped copies, reused for every exposure
  std::vector<float> exposure_map(n);
  RowPass pr, pt;
  for (int i = 0; i < count; ++i) {
    const float scale = std::pow(2.0f, start + static_cast<float>(i) * step);
    for (auto [src, dst] : {std::pair{&r, &rl}, std::pair{&t, &tl}})
      for (int c = 0; c < src->count; ++c)
        for (size_t j = 0; j < n; ++j) {
          const float v = src->c[c][j] * scale;
          dst->c[c][j] = std::clamp((v * v * kToneN2 + v * kToneN1) / (v * v * kToneD2 + v * kToneD1 + kToneD0), 0.0f, 1.0f);
        }
    const float* rp[3] = {rl.at(0), rl.at(1), rl.at(2)};
    const float* tp[3] = {tl.at(0), tl.at(1), tl.at(2)};
    ldr_map(k, rp, tp, width, height, pr, pt, exposure_map.data());
    for (size_t j = 0; j < n; ++j) res.map[j] = std::max(res.map[j], exposure_map[j]);
  }
  double sum = 0;
  for (const float v : res.map) sum += v;
  res.mean = sum / static_cast<double>(n);
  return res;
}

}  // namespace bs::cmp
