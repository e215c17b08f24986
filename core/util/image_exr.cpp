// EXR encoding and decoding through OpenEXR's C++ library (layout:
// image_exr.h). Both work on bytes in memory: the writer's bytes go through
// fileio's checked writes (OpenEXR's own file stream reports no error for an
// image small enough to sit in its buffer until the file is closed), and the
// reader decodes a file read whole after the regular-file check.
#include "core/util/image_exr.h"

#include <fmt/format.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "core/util/error.h"
#include "core/util/fileio.h"

namespace bs {

bool is_state_channel(std::string_view name) {
  const size_t dot = name.find('.');
  return dot != std::string_view::npos && dot > 0 && name.substr(dot + 1).rfind("state.", 0) == 0;
}

namespace {
constexpr std::pair<ExrCompression, const char*> kCompressionNames[] = {
    {ExrCompression::none, "none"}, {ExrCompression::rle, "rle"}, {ExrCompression::zips, "zips"},
    {ExrCompression::zip, "zip"},   {ExrCompression::piz, "piz"}};

Imf::Compression to_imf(ExrCompression c) {
  switch (c) {
    case ExrCompression::rle: return Imf::RLE_COMPRESSION;
    case ExrCompression::zips: return Imf::ZIPS_COMPRESSION;
    case ExrCompression::zip: return Imf::ZIP_COMPRESSION;
    case ExrCompression::piz: return Imf::PIZ_COMPRESSION;
    case ExrCompression::none: break;
  }
  return Imf::NO_COMPRESSION;
}

// OpenEXR output into a growing byte vector.
class VectorOStream : public Imf::OStream {
 public:
  explicit VectorOStream(std::vector<unsigned char>& bytes) : Imf::OStream("memory"), bytes_(bytes) {}
  void write(const char c[], int n) override {
    const size_t end = pos_ + static_cast<size_t>(n);
    if (end > bytes_.size()) {
      if (end > bytes_.capacity()) bytes_.reserve(std::max(end, 2 * bytes_.capacity()));
      bytes_.resize(end);
    }
    std::memcpy(bytes_.data() + pos_, c, static_cast<size_t>(n));
    pos_ = end;
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = static_cast<size_t>(pos); }

 private:
  std::vector<unsigned char>& bytes_;
  size_t pos_ = 0;
};

// OpenEXR input from bytes in memory; reads past the end throw (OpenEXR turns
// that into its "unexpected end of file" errors, never a read out of bounds).
class MemoryIStream : public Imf::IStream {
 public:
  explicit MemoryIStream(std::string_view bytes) : Imf::IStream("memory"), bytes_(bytes) {}
  bool isMemoryMapped() const override { return true; }
  char* readMemoryMapped(int n) override {
    check(n);
    char* p = const_cast<char*>(bytes_.data()) + pos_;  // OpenEXR only reads through it
    pos_ += static_cast<size_t>(n);
    return p;
  }
  bool read(char c[], int n) override {
    check(n);
    std::memcpy(c, bytes_.data() + pos_, static_cast<size_t>(n));
    pos_ += static_cast<size_t>(n);
    return pos_ < bytes_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = static_cast<size_t>(std::min<uint64_t>(pos, bytes_.size())); }

 private:
  void check(int n) const {
    if (n < 0 || static_cast<size_t>(n) > bytes_.size() - pos_) throw std::runtime_error("unexpected end of file");
  }
  std::string_view bytes_;
  size_t pos_ = 0;
};

Imf::Header make_header(const Image& img, const char* name, ExrCompression c) {
  Imf::Header h(img.width, img.height);
  h.setName(name);
  h.setType(Imf::SCANLINEIMAGE);
  h.compression() = to_imf(c);
  return h;
}

// The layer OpenImageIO grouped a channel by: the name before its last dot.
std::string_view layer_of(std::string_view name) {
  const size_t dot = name.rfind('.');
  return dot == std::string_view::npos ? std::string_view() : name.substr(0, dot);
}
}  // namespace

const char* to_string(ExrCompression c) {
  for (const auto& [v, n] : kCompressionNames)
    if (v == c) return n;
  return "?";
}

bool parse_exr_compression(std::string_view name, ExrCompression& out) {
  for (const auto& [v, n] : kCompressionNames)
    if (name == n) {
      out = v;
      return true;
    }
  return false;
}

std::vector<unsigned char> encode_exr(const Image& img, const std::string& path, const ExrLayout& layout) {
  const size_t nc = img.channels.size();
  const size_t npix = static_cast<size_t>(std::max(img.width, 0)) * static_cast<size_t>(std::max(img.height, 0));
  if (img.width <= 0 || img.height <= 0 || nc == 0)
    throw std::runtime_error(fmt::format("cannot write '{}': empty image ({} x {}, {} channels)", path, img.width,
                                         img.height, nc));
  if (img.data.size() != nc)
    throw std::runtime_error(fmt::format("cannot write '{}': {} channel names, {} planes", path, nc, img.data.size()));
  Imf::Header image_h = make_header(img, kImagePartName, layout.image);
  Imf::Header state_h = make_header(img, kStatePartName, layout.state);
  Imf::FrameBuffer image_fb, state_fb;
  const size_t row = sizeof(float) * static_cast<size_t>(img.width);
  auto add = [&](Imf::Header& h, Imf::FrameBuffer& fb, const std::string& name, const std::vector<float>& plane) {
    if (h.channels().findChannel(name) || (&h == &image_h && state_h.channels().findChannel(name)))
      throw std::runtime_error(fmt::format("cannot write '{}': channel '{}' twice", path, name));
    h.channels().insert(name, Imf::Channel(Imf::FLOAT));
    // OpenEXR only reads through the slice when writing.
    fb.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(plane.data())), sizeof(float),
                               row));
  };
  bool any_image = false;
  for (size_t c = 0; c < nc; ++c) {
    if (img.data[c].size() != npix)
      throw std::runtime_error(fmt::format("cannot write '{}': channel '{}' has {} values for {} pixels", path,
                                           img.channels[c], img.data[c].size(), npix));
    if (img.channels[c].empty()) throw std::runtime_error(fmt::format("cannot write '{}': unnamed channel", path));
    const bool state = is_state_channel(img.channels[c]);
    any_image = any_image || !state;
    if (state) add(state_h, state_fb, img.channels[c], img.data[c]);
  }
  // A file of state alone (none is written today) keeps it in part 0.
  Imf::Header& first = any_image ? image_h : state_h;
  Imf::FrameBuffer& first_fb = any_image ? image_fb : state_fb;
  for (size_t c = 0; c < nc; ++c)
    if (!is_state_channel(img.channels[c])) add(image_h, image_fb, img.channels[c], img.data[c]);
  const int lum = img.channel_index(kLuminanceSource);
  if (layout.luminance && any_image && lum >= 0 && img.channel_index("Y") < 0) {
    add(image_h, image_fb, "Y", img.data[static_cast<size_t>(lum)]);
    image_h.insert(kLuminanceAttribute, Imf::StringAttribute(kLuminanceSource));
  }
  for (const auto& [k, v] : img.meta)
    if (!v.empty()) first.insert("beamshaft:" + k, Imf::StringAttribute(v));

  std::vector<Imf::Header> headers{first};
  std::vector<Imf::FrameBuffer*> fbs{&first_fb};
  if (any_image && state_h.channels().begin() != state_h.channels().end()) {
    headers.push_back(state_h);
    fbs.push_back(&state_fb);
  }
  std::vector<unsigned char> bytes;
  bytes.reserve(npix * sizeof(float) * (nc + 1) + 65536 + 8 * static_cast<size_t>(img.height) * headers.size());
  try {
    VectorOStream os(bytes);
    Imf::MultiPartOutputFile file(os, headers.data(), static_cast<int>(headers.size()));
    for (size_t p = 0; p < headers.size(); ++p) {
      Imf::OutputPart part(file, static_cast<int>(p));
      part.setFrameBuffer(*fbs[p]);
      part.writePixels(img.height);
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("cannot write '{}': {}", path, e.what()));
  }
  return bytes;
}

Image decode_exr(std::string_view bytes, const std::string& name) {
  // Headers larger than any image or grid (core/util/image.h) are refused by
  // OpenEXR itself before it allocates the chunk table or a line buffer.
  static std::once_flag limits;
  std::call_once(limits, [] {
    Imf::Header::setMaxImageSize(static_cast<int>(kMaxExrSide), static_cast<int>(kMaxExrSide));
    Imf::Header::setMaxTileSize(static_cast<int>(kMaxExrSide), static_cast<int>(kMaxExrSide));
  });
  MemoryIStream is(bytes);
  std::unique_ptr<Imf::MultiPartInputFile> file;
  try {
    file = std::make_unique<Imf::MultiPartInputFile>(is, 0);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("cannot read EXR '{}': {}", name, e.what()));
  }
  // Every part's header first: the sizes are checked before a pixel buffer exists.
  const int parts = file->parts();
  long long nc = 0;
  const Imath::Box2i dw = file->header(0).dataWindow();
  const long long w = static_cast<long long>(dw.max.x) - dw.min.x + 1, h = static_cast<long long>(dw.max.y) - dw.min.y + 1;
  struct Chan {
    std::string name;
    int part;
  };
  std::vector<Chan> chans;
  for (int p = 0; p < parts; ++p) {
    const Imf::Header& hd = file->header(p);
    if (hd.hasType() && hd.type() != Imf::SCANLINEIMAGE && hd.type() != Imf::TILEDIMAGE)
      throw InputError(fmt::format("EXR '{}' part {} is a deep image ({}), not supported", name, p, hd.type()));
    if (hd.dataWindow() != dw)
      throw InputError(fmt::format("EXR '{}' has parts of different data windows", name));
    for (auto it = hd.channels().begin(); it != hd.channels().end(); ++it) {
      if (it.channel().xSampling != 1 || it.channel().ySampling != 1)
        throw InputError(fmt::format("EXR '{}' has subsampled channel '{}', not supported", name, it.name()));
      chans.push_back({it.name(), p});
      ++nc;
    }
  }
  if (w <= 0 || h <= 0 || nc <= 0 || w > kMaxExrSide || h > kMaxExrSide || nc > kMaxExrChannels ||
      w * nc > kMaxExrScanlineValues)
    throw InputError(fmt::format("EXR '{}' has an unusable size: {} x {} pixels, {} channels", name, w, h, nc));
  // The writer's Y copy (marked in part 0) is not part of the Image.
  const auto* lum = file->header(0).findTypedAttribute<Imf::StringAttribute>(kLuminanceAttribute);
  if (lum)
    chans.erase(std::remove_if(chans.begin(), chans.end(), [](const Chan& c) { return c.part == 0 && c.name == "Y"; }),
                chans.end());
  // OpenImageIO's order (the one callers saw before): layer by layer, stable.
  std::stable_sort(chans.begin(), chans.end(),
                   [](const Chan& a, const Chan& b) { return layer_of(a.name) < layer_of(b.name); });
  Image img(static_cast<int>(w), static_cast<int>(h));
  for (const Chan& c : chans) {
    if (img.channel_index(c.name) >= 0) throw InputError(fmt::format("EXR '{}' has channel '{}' twice", name, c.name));
    img.channels.push_back(c.name);
    img.data.emplace_back();
  }
  try {
    // Decode in blocks of rows and let the planes grow with what was decoded:
    // a corrupt file that claims a large size fails with little allocated.
    const long long rows = std::max(1LL, (1LL << 22) / (w * nc));
    for (int p = 0; p < parts; ++p) {
      Imf::InputPart part(*file, p);
      for (long long y0 = 0; y0 < h; y0 += rows) {
        const long long y1 = std::min(h, y0 + rows);
        const size_t n = static_cast<size_t>((y1 - y0) * w);
        Imf::FrameBuffer fb;
        for (size_t c = 0; c < chans.size(); ++c) {
          if (chans[c].part != p) continue;
          auto& plane = img.data[c];
          const size_t at = plane.size();
          plane.resize(at + n);
          // Slice base: where pixel (dw.min.x, dw.min.y + 0) would be, so that
          // row dw.min.y + y0 lands at plane[at]. Integer arithmetic: the base
          // itself may lie outside the plane.
          const intptr_t base = reinterpret_cast<intptr_t>(plane.data() + at) -
                                static_cast<intptr_t>(sizeof(float)) *
                                    ((static_cast<intptr_t>(dw.min.y) + y0) * w + dw.min.x);
          fb.insert(chans[c].name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(base), sizeof(float),
                                              sizeof(float) * static_cast<size_t>(w)));
        }
        part.setFrameBuffer(fb);
        part.readPixels(dw.min.y + static_cast<int>(y0), dw.min.y + static_cast<int>(y1) - 1);
      }
    }
  } catch (const std::exception& e) {
    throw InputError(fmt::format("EXR '{}' is corrupt: {}", name, e.what()));
  }
  for (int p = 0; p < parts; ++p)
    for (auto it = file->header(p).begin(); it != file->header(p).end(); ++it) {
      const std::string key = it.name();
      const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
      if (s && key.rfind("beamshaft:", 0) == 0) img.meta.emplace(key.substr(10), s->value());  // part 0 first
    }
  return img;
}

std::vector<unsigned char> encode_exr(const Image& img, const std::string& path) {
  return encode_exr(img, path, ExrLayout{});
}

Image read_exr(const std::string& path) {
  std::string bytes;
  try {
    bytes = read_text_file(path);  // the regular-file check, then every byte
  } catch (const InputError& e) {
    throw InputError(fmt::format("cannot read EXR '{}': {}", path, e.what()));
  }
  return decode_exr(bytes, path);
}

}  // namespace bs
