#pragma once
// Multi-channel float images and (z, r) grids, written as OpenEXR (through
// OpenEXR's own library, core/util/image_exr.h has the file layout) with metadata,
// and 8-bit PNG previews (libpng). Channel data are row-major, row 0 at the
// top (for Psi grids: row = z bin, column = r bin). Files are encoded in
// memory and written through core/util/fileio.h (checked writes to a temporary,
// renamed when verified), so a final name never holds a partial file, and a
// full disk is an error that leaves the old file.
#include <deque>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace bs {

struct Image {
  int width = 0, height = 0;
  std::vector<std::string> channels;         // names, e.g. "total", "total.var"
  // One plane per channel, width*height. A deque, so the reference that
  // add_channel returns stays valid when more channels are added.
  std::deque<std::vector<float>> data;
  // Written as string attributes "beamshaft:<key>"; an empty value is not
  // written (as OpenImageIO did before), so it does not read back.
  std::map<std::string, std::string> meta;

  Image() = default;
  Image(int w, int h) : width(w), height(h) {}
  // The returned plane stays valid while more channels are added (data is a
  // deque), so `auto& a = add_channel("a"); auto& b = add_channel("b");` is safe.
  std::vector<float>& add_channel(const std::string& name);
  int channel_index(const std::string& name) const;  // -1 if absent
  const std::vector<float>& channel(const std::string& name) const;  // throws if absent
};

// Writes EXR (float32, uncompressed; image channels in part 0 "image", resume
// state "<tool>.state.*" in part 1 "state", a "Y" copy of "medium" for
// viewers: core/util/image_exr.h). Throws std::runtime_error on failure (InputError
// for a destination that is not a regular file).
void write_exr(const std::string& path, const Image& img);
// The bytes write_exr writes (path only names the file in messages), for
// outputs written together through fileio.h's OutputSet.
std::vector<unsigned char> encode_exr(const Image& img, const std::string& path);
std::string_view byte_view(const std::vector<unsigned char>& bytes);
// Largest EXR read_exr accepts. They cover every image and Psi grid a scene
// may ask for (core/scene/scene.h) with every channel the tools write.
inline constexpr long long kMaxExrSide = 20000;
inline constexpr long long kMaxExrChannels = 4096;
inline constexpr long long kMaxExrScanlineValues = 1LL << 20;  // width x channels
// Reads every channel of every part (merged into one Image; the writer's "Y"
// copy is dropped, so an image reads back exactly as it was written) and the
// beamshaft metadata. Single-part files of older versions read as before.
// Channels come layer by layer ("a", "b", then "a.var", ...), as OpenImageIO
// listed them. Throws InputError naming the file on a missing, corrupt,
// truncated or oversized file, or one that is not a regular file (a FIFO,
// /dev/zero: refused before a byte is read).
Image read_exr(const std::string& path);
// How a preview draws its channel (core/util/preview.h). Default: 8-bit grey sRGB,
// exposure chosen so that the 99th percentile maps to 0.9.
struct PreviewOptions {
  bool false_colour = false;  // cubehelix over 3 decades below the same white point (log scale)
  bool colour_bar = false;    // a bar with its values on the right (RGB PNG)
};
// PNG preview of one channel; never used for numbers.
void write_png_preview(const std::string& path, const Image& img, const std::string& channel,
                       const PreviewOptions& o = {});
std::vector<unsigned char> encode_png_preview(const Image& img, const std::string& channel, const std::string& path,
                                              const PreviewOptions& o = {});

}  // namespace bs
