// Image, the write helpers and the preview's tone mapping; the formats are
// image_exr.cpp (OpenEXR) and image_png.cpp (libpng).
#include "core/util/image.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/image_png.h"
#include "core/util/preview.h"

namespace bs {

std::vector<float>& Image::add_channel(const std::string& name) {
  if (channel_index(name) >= 0) throw std::logic_error("duplicate channel " + name);
  channels.push_back(name);
  data.emplace_back(static_cast<size_t>(width) * height, 0.0f);
  return data.back();
}

int Image::channel_index(const std::string& name) const {
  for (size_t i = 0; i < channels.size(); ++i)
    if (channels[i] == name) return static_cast<int>(i);
  return -1;
}

const std::vector<float>& Image::channel(const std::string& name) const {
  const int i = channel_index(name);
  if (i < 0) throw std::out_of_range("no channel '" + name + "'");
  return data[static_cast<size_t>(i)];
}

std::string_view byte_view(const std::vector<unsigned char>& b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

void write_exr(const std::string& path, const Image& img) {
  atomic_write_bytes(path, byte_view(encode_exr(img, path)));
}

std::vector<unsigned char> encode_png_preview(const Image& img, const std::string& channel, const std::string& path,
                                              const PreviewOptions& o) {
  const auto& v = img.channel(channel);
  if (o.false_colour || o.colour_bar) {
    const Scale s = o.false_colour ? log_scale_of(v) : grey_scale_of(v);
    Rgb8 rgb = false_colour(v, img.width, img.height, s);
    if (o.colour_bar) rgb = with_colour_bar(rgb, s);
    return encode_png_rgb8(rgb.width, rgb.height, rgb.px.data(), path);
  }
  std::vector<float> sorted;
  for (float x : v)
    if (std::isfinite(x) && x > 0) sorted.push_back(x);
  float p99 = 1.0f;
  if (!sorted.empty()) {
    const size_t k = static_cast<size_t>(0.99 * (sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
    p99 = sorted[k] > 0 ? sorted[k] : 1.0f;
  }
  std::vector<unsigned char> px(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    double x = std::isfinite(v[i]) ? std::max(0.0f, v[i]) * 0.9 / p99 : 0.0;
    x = std::min(1.0, x);
    const double srgb = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;
    px[i] = static_cast<unsigned char>(std::lround(255.0 * srgb));
  }
  return encode_png_gray8(img.width, img.height, px.data(), path);
}

void write_png_preview(const std::string& path, const Image& img, const std::string& channel,
                       const PreviewOptions& o) {
  atomic_write_bytes(path, byte_view(encode_png_preview(img, channel, path, o)));
}

}  // namespace bs
