#include "image.h"

#include <fmt/format.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "error.h"
#include "fileio.h"
#include "scene.h"

namespace bs {

static_assert(kMaxExrSide >= kMaxImageSide && kMaxExrSide >= kMaxGridSide,
              "read_exr must accept every image and grid a scene can ask for");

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

namespace {
// OpenImageIO writes into memory (an IOProxy), so that every byte then goes
// through fileio's checked writes: OpenEXR's own stream reports no error for
// an image small enough to sit in its buffer until the file is closed.
std::vector<unsigned char> encode(const std::string& format, const std::string& path, const OIIO::ImageSpec& spec,
                                  OIIO::TypeDesc type, const void* pixels) {
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  auto out = OIIO::ImageOutput::create(format);
  if (!out || !out->supports("ioproxy") || !out->set_ioproxy(&proxy) || !out->open("memory." + format, spec))
    throw std::runtime_error(fmt::format("cannot write '{}': {}", path, out ? out->geterror() : OIIO::geterror()));
  if (!out->write_image(type, pixels) || !out->close())
    throw std::runtime_error(fmt::format("cannot write '{}': {}", path, out->geterror()));
  return bytes;
}

}  // namespace

std::string_view byte_view(const std::vector<unsigned char>& b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

std::vector<unsigned char> encode_exr(const Image& img, const std::string& path) {
  const int nc = static_cast<int>(img.channels.size());
  if (img.width <= 0 || img.height <= 0 || nc <= 0)
    throw std::runtime_error(fmt::format("cannot write '{}': empty image ({} x {}, {} channels)", path, img.width,
                                         img.height, nc));
  OIIO::ImageSpec spec(img.width, img.height, nc, OIIO::TypeDesc::FLOAT);
  spec.channelnames = img.channels;
  spec.attribute("compression", "zip");
  for (const auto& [k, v] : img.meta) spec.attribute("beamshaft:" + k, v);
  std::vector<float> interleaved(static_cast<size_t>(img.width) * img.height * nc);
  for (int c = 0; c < nc; ++c)
    for (size_t i = 0; i < static_cast<size_t>(img.width) * img.height; ++i)
      interleaved[i * nc + c] = img.data[c][i];
  return encode("exr", path, spec, OIIO::TypeDesc::FLOAT, interleaved.data());
}

void write_exr(const std::string& path, const Image& img) {
  atomic_write_bytes(path, byte_view(encode_exr(img, path)));
}

Image read_exr(const std::string& path) {
  // Before OpenImageIO opens it: a FIFO blocks and /dev/zero is read forever.
  try {
    check_regular_input(path);
  } catch (const InputError& e) {
    throw InputError(fmt::format("cannot read EXR '{}': {}", path, e.what()));
  }
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw InputError(fmt::format("cannot read EXR '{}': {}", path, OIIO::geterror()));
  const OIIO::ImageSpec& spec = in->spec();
  const long long w = spec.width, h = spec.height, nc = spec.nchannels;
  // OpenImageIO converts through a buffer of at least 256 scanlines, so the
  // scanline length is what must stay bounded (a 1e7-pixel-wide header would
  // ask it for gigabytes before a single pixel is decoded).
  if (w <= 0 || h <= 0 || nc <= 0 || w > kMaxExrSide || h > kMaxExrSide || nc > kMaxExrChannels ||
      w * nc > kMaxExrScanlineValues)
    throw InputError(fmt::format("EXR '{}' has an unusable size: {} x {} pixels, {} channels", path, w, h, nc));
  Image img(spec.width, spec.height);
  std::vector<std::vector<float>> planes(static_cast<size_t>(nc));
  // Decode in blocks of rows and let the planes grow with what was decoded:
  // a corrupt file that claims a large size fails with little allocated.
  const long long rows = std::max(1LL, (1LL << 22) / (w * nc));
  std::vector<float> block;
  for (long long y0 = 0; y0 < h; y0 += rows) {
    const long long y1 = std::min(h, y0 + rows);
    block.resize(static_cast<size_t>((y1 - y0) * w * nc));
    if (!in->read_scanlines(0, 0, spec.y + static_cast<int>(y0), spec.y + static_cast<int>(y1), 0, 0,
                            static_cast<int>(nc), OIIO::TypeDesc::FLOAT, block.data()))
      throw InputError(fmt::format("EXR '{}' is corrupt: {}", path, in->geterror()));
    const size_t n = static_cast<size_t>((y1 - y0) * w);
    for (size_t c = 0; c < planes.size(); ++c) {
      auto& plane = planes[c];
      const size_t at = plane.size();
      plane.resize(at + n);
      for (size_t i = 0; i < n; ++i) plane[at + i] = block[i * static_cast<size_t>(nc) + c];
    }
  }
  for (long long c = 0; c < nc; ++c) {
    if (img.channel_index(spec.channelnames[static_cast<size_t>(c)]) >= 0)
      throw InputError(fmt::format("EXR '{}' has channel '{}' twice", path, spec.channelnames[static_cast<size_t>(c)]));
    img.channels.push_back(spec.channelnames[static_cast<size_t>(c)]);
    img.data.push_back(std::move(planes[static_cast<size_t>(c)]));
  }
  for (const auto& p : spec.extra_attribs) {
    const std::string name = p.name().string();
    if (name.rfind("beamshaft:", 0) == 0) img.meta[name.substr(10)] = p.get_string();
  }
  in->close();
  return img;
}

std::vector<unsigned char> encode_png_preview(const Image& img, const std::string& channel, const std::string& path) {
  const auto& v = img.channel(channel);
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
  const OIIO::ImageSpec spec(img.width, img.height, 1, OIIO::TypeDesc::UINT8);
  return encode("png", path, spec, OIIO::TypeDesc::UINT8, px.data());
}

void write_png_preview(const std::string& path, const Image& img, const std::string& channel) {
  atomic_write_bytes(path, byte_view(encode_png_preview(img, channel, path)));
}

}  // namespace bs
