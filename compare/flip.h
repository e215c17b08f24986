#pragma once
// FLIP: the perceptual difference between a reference image and a test image
// as a viewer flipping between them would see it.
//   LDR-FLIP: Andersson, Nilsson, Akenine-Moeller, Oskarsson, Astroem,
//     Fairchild, "FLIP: A Difference Evaluator for Alternating Images", HPG 2020.
//   HDR-FLIP: Andersson, Nilsson, Shirley, Akenine-Moeller, "Visualizing Errors
//     in Rendered High Dynamic Range Images", Eurographics 2021 (short papers).
//
// Per pixel, a colour error (the images filtered by contrast sensitivity
// functions in the opponent space YCxCz, then the HyAB distance of their
// Hunt-adjusted CIELAB colours, compressed to [0,1]) is raised to the power
// 1 - (feature error), where the feature error compares edge and point
// detectors on the achromatic channel. HDR-FLIP tone maps both images (ACES,
// as the paper) at several exposures from c_start to c_stop and keeps the
// per-pixel maximum of the LDR-FLIP maps.
//
// Conventions:
// - Pixels are row-major, row 0 at the top (core/util/image.h); with 3 channels
//   they are interleaved R,G,B per pixel. One channel is grey: R = G = B.
// - Values are linear RGB (sRGB primaries, D65): radiance for HDR, [0,1] for
//   LDR (FlipOptions::srgb_encoded takes sRGB-encoded LDR values instead).
// - An exposure c scales the image by 2^c (stops) before tone mapping.
// - The map's values are in [0,1]; 0 means no perceived difference.
// - Colour error and the exposure range come from the reference, so FLIP is
//   not symmetric in HDR; LDR-FLIP is symmetric in its two images.
// Deterministic: the map and the mean are bit-identical for any thread count
// (every pixel is computed alone; the mean is summed in row order in double).
#include <optional>
#include <vector>

namespace bs::cmp {

// 0.7 m from a 0.7 m wide monitor with 3840 pixels across: pixels per degree
// of visual angle, the value of both papers and their reference code.
inline constexpr double kFlipDefaultPixelsPerDegree = 0.7 * (3840.0 / 0.7) * (3.14159265358979323846 / 180.0);

struct FlipOptions {
  double pixels_per_degree = kFlipDefaultPixelsPerDegree;  // > 0
  // HDR only. Unset: computed from the reference as in the HDR-FLIP paper,
  // c_start = log2(x_0.85 / Y_max), c_stop = log2(x_0.85 / Y_median), where
  // the tone mapper maps x_0.85 to 0.85 and Y is the reference's luminance.
  // A reference more than half black has Y_median = 0 (c_stop infinite);
  // there the median of its non-zero pixels is used.
  std::optional<double> start_exposure, stop_exposure;  // stops; start <= stop
  int exposures = 0;  // HDR only: 0 = max(2, ceil(stop - start)), else >= 2
  bool srgb_encoded = false;  // LDR only: inputs are sRGB-encoded, decoded first
};

struct FlipResult {
  double mean = 0;          // mean of map
  std::vector<float> map;   // width * height, row-major, each in [0,1]
  // HDR: the exposure range and the number of exposures used (given or
  // automatic). LDR: exposures = 0 and the range is 0.
  double start_exposure = 0, stop_exposure = 0;
  int exposures = 0;
};

// channels is 1 or 3, width and height >= 1, both images the same size.
// Throws InputError (core/util/error.h) for a bad size or option, for a
// non-finite or negative value (naming the image and pixel), for an LDR value
// above 1, and for an automatic exposure range of an all-black reference.
FlipResult flip_hdr(const float* reference, const float* test, int width, int height, int channels,
                    const FlipOptions& options = {});
FlipResult flip_ldr(const float* reference, const float* test, int width, int height, int channels,
                    const FlipOptions& options = {});

}  // namespace bs::cmp
