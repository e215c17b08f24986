#pragma once
// Multi-channel float images and (z, r) grids, written as OpenEXR with
// metadata through OpenImageIO. Channel data are row-major, row 0 at the top
// (for Psi grids: row = z bin, column = r bin). Files are written to a
// temporary name and renamed, so a final name never holds a partial file.
#include <deque>
#include <map>
#include <string>
#include <vector>

namespace bs {

struct Image {
  int width = 0, height = 0;
  std::vector<std::string> channels;         // names, e.g. "total", "total.var"
  // One plane per channel, width*height. A deque, so the reference that
  // add_channel returns stays valid when more channels are added.
  std::deque<std::vector<float>> data;
  std::map<std::string, std::string> meta;   // written as string attributes "beamshaft:<key>"

  Image() = default;
  Image(int w, int h) : width(w), height(h) {}
  // The returned plane stays valid while more channels are added (data is a
  // deque), so `auto& a = add_channel("a"); auto& b = add_channel("b");` is safe.
  std::vector<float>& add_channel(const std::string& name);
  int channel_index(const std::string& name) const;  // -1 if absent
  const std::vector<float>& channel(const std::string& name) const;  // throws if absent
};

// Writes EXR (float32, ZIP compression). Throws std::runtime_error on failure.
void write_exr(const std::string& path, const Image& img);
// Largest EXR read_exr accepts. They cover every image and Psi grid a scene
// may ask for (core/scene.h) with every channel the tools write.
inline constexpr long long kMaxExrSide = 20000;
inline constexpr long long kMaxExrChannels = 4096;
inline constexpr long long kMaxExrScanlineValues = 1LL << 20;  // width x channels
// Reads every channel and the beamshaft metadata; throws InputError naming the
// file on a missing, corrupt or oversized file.
Image read_exr(const std::string& path);
// 8-bit sRGB preview of one channel, exposure chosen so that the 99th
// percentile maps to 0.9 (grey); never used for numbers.
void write_png_preview(const std::string& path, const Image& img, const std::string& channel);

}  // namespace bs
