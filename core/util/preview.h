#pragma once
// PNG previews for people, never for numbers: false-colour maps, colour bars
// with their values, and side-by-side panels. The grey preview of image.h
// stays the default of the tools; these are what `--png-style false-colour`,
// `--png-colour-bar` and `compare score --map` draw.
//
// Conventions: an Rgb8 is row-major, row 0 at the top, 3 bytes per pixel in
// sRGB. A Scale maps a value to t in [0, 1] (the colour map's argument):
//   log:    t = log10(v / lo) / log10(hi / lo), v <= lo -> 0 (non-positive too)
//   signed: t = (v / hi + 1) / 2, so 0 is the middle (lo = -hi)
//   grey:   t = sRGB(v / hi) clipped to [0, 1] (the grey preview's curve)
// Values outside the range are clipped; NaN and infinities draw magenta, so a
// broken pixel is seen, not hidden.
#include <string>
#include <vector>

namespace bs {

struct Rgb8 {
  int width = 0, height = 0;
  std::vector<unsigned char> px;  // width*height*3
  Rgb8() = default;
  Rgb8(int w, int h, unsigned char fill = 0);
  unsigned char* at(int x, int y) { return px.data() + 3 * (static_cast<size_t>(y) * width + x); }
};

struct Colour {
  double r, g, b;  // sRGB in [0, 1]
};

// Cubehelix (D. A. Green 2011, Bull. Astr. Soc. India 39, 289): black to
// white through a helix in colour space, luminance rising monotonically with
// t, so it reads in grey print and for colour-blind readers.
Colour cubehelix(double t);
// Blue, grey at t = 0.5, red: for signed errors.
Colour diverging(double t);
// Rec. 709 luma of an sRGB colour (the tests' monotonicity measure).
double luma(Colour c);

struct Scale {
  enum class Kind { log, signed_linear, grey } kind = Kind::log;
  double lo = 1e-3, hi = 1;  // log: 0 < lo < hi; signed: hi > 0 is the half-range; grey: hi = white
  double t_of(double v) const;     // in [0, 1]; NaN for a non-finite v
  double value_at(double t) const;  // the inverse, for the bar's labels
  Colour colour(double t) const;  // log: cubehelix, signed: diverging, grey: t, t, t
};

// The log scale of an HDR image: hi puts the 99th percentile of the positive
// finite values at 0.9 (as the grey preview's exposure), lo = hi / 10^decades.
Scale log_scale_of(const std::vector<float>& v, double decades = 3);
// The grey preview's scale: the same white point, no lower end.
Scale grey_scale_of(const std::vector<float>& v);
// The signed scale of an error map: +-(99th percentile of |v| over mask,
// every value when mask is empty); 1 when all are 0.
Scale signed_scale_of(const std::vector<float>& v, const std::vector<float>& mask = {});

Rgb8 false_colour(const std::vector<float>& v, int width, int height, const Scale& s);
// The image with a vertical colour bar on its right and the values of its
// ticks (decades for log, -hi/0/+hi for signed, quarters for grey), padded below if the image is
// too short for the labels.
Rgb8 with_colour_bar(const Rgb8& img, const Scale& s);
// Panels left to right, tops aligned, a dark gap between them.
Rgb8 side_by_side(const std::vector<Rgb8>& panels);
// A tick label as the bar draws it: "1e-3", "0", "-2.5e-4", "0.5", "25", "1e2".
std::string tick_label(double v);

}  // namespace bs
