#pragma once
// The EXR file layout of core/util/image.h, and the encoder with its compression
// choice exposed for the benchmark and the tests.
//
// Layout (written by encode_exr, OpenEXR 3 library, float32 scanlines):
//   part 0 "image": every channel that is not resume state, the metadata as
//     string attributes "beamshaft:<key>", and "Y", a copy of the main channel
//     "medium" when the image has one (viewers such as tev show Y as
//     luminance), named in the string attribute kLuminanceAttribute.
//   part 1 "state": the channels "<tool>.state.*" (pt.state.*, pc.state.*),
//     only the resume files' accumulators, so viewers list image layers first
//     and OpenEXR readers that read part 0 only (reports/exr.py) skip them.
// An image without state channels is a single-part file. read_exr merges all
// parts and drops the marked Y, so callers see the Image that was written.
// Older files (one part, OpenImageIO, ZIP, no Y) read exactly as before.
#include <string>
#include <string_view>
#include <vector>

#include "core/util/image.h"

namespace bs {

inline constexpr const char* kImagePartName = "image";
inline constexpr const char* kStatePartName = "state";
inline constexpr const char* kLuminanceSource = "medium";
// Not "beamshaft:..." so that it never shows up in Image::meta.
inline constexpr const char* kLuminanceAttribute = "beamshaftLuminanceOf";

// True for "<tool>.state.<rest>": the second dot-separated name is "state".
bool is_state_channel(std::string_view name);

// OpenEXR's compressions that keep float32 exactly (lossless).
enum class ExrCompression { none, rle, zips, zip, piz };
const char* to_string(ExrCompression c);
bool parse_exr_compression(std::string_view name, ExrCompression& out);

// Compression of each part. Measured on a 640x480 path tracer output with
// bench_exr_write (README, "Start-up and EXR writes"): none is 5-20x faster
// to write than any lossless compressor, which save 25-50% at best on these
// noisy float images, so both parts are uncompressed by default.
struct ExrLayout {
  ExrCompression image = ExrCompression::none;
  ExrCompression state = ExrCompression::none;
  bool luminance = true;  // write the Y copy of kLuminanceSource
};

std::vector<unsigned char> encode_exr(const Image& img, const std::string& path, const ExrLayout& layout);
// read_exr on bytes in memory (name only appears in messages): the fuzz target.
Image decode_exr(std::string_view bytes, const std::string& name);

}  // namespace bs
