// The EXR layout of core/util/image_exr.h: every channel and attribute round-trips
// bit-exactly through the multi-part files, part 0 lists no state channel,
// files of the old single-part layout (written here through OpenEXR, as
// OpenImageIO wrote them) read as before, and truncated or corrupt files
// fail with the file's name.
#include <catch2/catch.hpp>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/util/error.h"
#include "core/util/image.h"
#include "core/util/image_exr.h"
#include "exr_refusal.h"
#include "tmpdir.h"

using namespace bs;
using bs::test::slurp;

namespace {

// Bits, so that NaN payloads and -0 count.
std::vector<uint32_t> bits(const std::vector<float>& v) {
  std::vector<uint32_t> b(v.size());
  std::memcpy(b.data(), v.data(), v.size() * sizeof(float));
  return b;
}

// A path tracer-like output: image channels, their variances, state channels
// of both tools, awkward floats and metadata.
Image sample_image() {
  Image img(9, 4);  // not square: a transposed read fails
  const char* names[] = {"total",       "medium",           "medium.var", "single", "pt.state.medium.s1.0",
                         "pt.state.medium.s2.2", "pc.state.0.1", "total.var",  "surface"};
  uint32_t seed = 12345;
  for (const char* n : names) {
    auto& p = img.add_channel(n);
    for (size_t i = 0; i < p.size(); ++i) {
      seed = seed * 1664525u + 1013904223u;
      uint32_t b = seed;
      float f;
      std::memcpy(&f, &b, sizeof f);  // every bit pattern, NaNs and denormals included
      p[i] = f;
    }
  }
  auto& m = img.data[1];
  m[0] = -0.0f;
  m[1] = std::numeric_limits<float>::infinity();
  m[2] = std::numeric_limits<float>::denorm_min();
  img.meta["scene"] = R"({"medium": {"sigma_t": 1}, "name": "µ \"quoted\"\n"})";
  img.meta["pt.state.image_sum"] = "0x1.1ba50df9d59f5p+13 0x0p+0";
  img.meta["seed"] = "42";
  img.meta["long"] = std::string(100000, 'x');
  img.meta["empty"] = "";  // not written (as OpenImageIO did)
  return img;
}

void check_same(const Image& got, const Image& want) {
  CHECK(got.width == want.width);
  CHECK(got.height == want.height);
  REQUIRE(got.channels.size() == want.channels.size());
  for (size_t c = 0; c < want.channels.size(); ++c) {
    INFO(want.channels[c]);
    REQUIRE(got.channel_index(want.channels[c]) >= 0);
    CHECK(bits(got.channel(want.channels[c])) == bits(want.data[c]));
  }
  std::map<std::string, std::string> meta;
  for (const auto& [k, v] : want.meta)
    if (!v.empty()) meta[k] = v;
  CHECK(got.meta == meta);
}

// The order OpenImageIO listed channels in: by layer (text before the last
// dot), file order (sorted) within a layer.
std::vector<std::string> oiio_order(std::vector<std::string> names) {
  std::sort(names.begin(), names.end());
  auto layer = [](const std::string& n) { return n.rfind('.') == std::string::npos ? "" : n.substr(0, n.rfind('.')); };
  std::stable_sort(names.begin(), names.end(), [&](auto& a, auto& b) { return layer(a) < layer(b); });
  return names;
}

std::vector<std::string> part_channels(const Imf::Header& h) {
  std::vector<std::string> v;
  for (auto it = h.channels().begin(); it != h.channels().end(); ++it) v.push_back(it.name());
  return v;
}

// A single-part file as OpenImageIO wrote it before (ZIP, no part name, no Y,
// OpenImageIO's own extra attributes), through OpenEXR's single-part API.
void write_old_layout(const std::string& path, const Image& img) {
  Imf::Header h(img.width, img.height);
  h.compression() = Imf::ZIP_COMPRESSION;
  h.insert("DateTime", Imf::StringAttribute("2026:12:21 17:35:30"));
  h.insert("oiio:ColorSpace", Imf::StringAttribute("Linear"));
  for (const auto& [k, v] : img.meta)
    if (!v.empty()) h.insert("beamshaft:" + k, Imf::StringAttribute(v));
  Imf::FrameBuffer fb;
  for (size_t c = 0; c < img.channels.size(); ++c) {
    h.channels().insert(img.channels[c], Imf::Channel(Imf::FLOAT));
    fb.insert(img.channels[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(img.data[c].data())),
                                          sizeof(float), sizeof(float) * img.width));
  }
  Imf::OutputFile out(path.c_str(), h);
  out.setFrameBuffer(fb);
  out.writePixels(img.height);
}

}  // namespace

TEST_CASE("EXR: every channel and attribute round-trips through the multi-part layout", "[image]") {
  test::TempDir dir("exrparts");
  const Image img = sample_image();
  const std::string f = dir.file("out.exr");
  write_exr(f, img);
  const Image back = read_exr(f);
  check_same(back, img);
  CHECK(back.channel_index("Y") < 0);  // the viewers' copy is not part of the Image
  CHECK(back.channels == oiio_order(img.channels));
  CHECK(back.meta.count("empty") == 0);

  // The file itself: part 0 "image" without state (but with Y = medium and the
  // metadata), part 1 "state" with all of it.
  Imf::MultiPartInputFile file(f.c_str());
  REQUIRE(file.parts() == 2);
  CHECK(file.header(0).name() == kImagePartName);
  CHECK(file.header(1).name() == kStatePartName);
  const auto p0 = part_channels(file.header(0)), p1 = part_channels(file.header(1));
  CHECK(p0 == std::vector<std::string>{"Y", "medium", "medium.var", "single", "surface", "total", "total.var"});
  CHECK(p1 == std::vector<std::string>{"pc.state.0.1", "pt.state.medium.s1.0", "pt.state.medium.s2.2"});
  for (const auto& n : p0) CHECK_FALSE(is_state_channel(n));
  for (const auto& n : p1) CHECK(is_state_channel(n));
  CHECK(file.header(0).findTypedAttribute<Imf::StringAttribute>("beamshaft:seed")->value() == "42");
  CHECK(file.header(1).findTypedAttribute<Imf::StringAttribute>("beamshaft:seed") == nullptr);
  CHECK(file.header(0).compression() == Imf::NO_COMPRESSION);
  std::vector<float> y(static_cast<size_t>(img.width) * img.height);
  Imf::FrameBuffer fb;
  fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(y.data()), sizeof(float), sizeof(float) * img.width));
  Imf::InputPart part(file, 0);
  part.setFrameBuffer(fb);
  part.readPixels(0, img.height - 1);
  CHECK(bits(y) == bits(img.channel("medium")));
}

TEST_CASE("EXR: state-free images are one part; Y only for medium, never over a channel Y", "[image]") {
  test::TempDir dir("exrone");
  Image img(3, 2);
  img.add_channel("medium")[4] = 2.5f;
  img.add_channel("medium.var")[1] = 1e-30f;
  const std::string f = dir.file("a.exr");
  write_exr(f, img);
  {
    Imf::MultiPartInputFile file(f.c_str());
    CHECK(file.parts() == 1);
    CHECK(part_channels(file.header(0)) == std::vector<std::string>{"Y", "medium", "medium.var"});
  }
  check_same(read_exr(f), img);

  Image psi(4, 5);
  psi.add_channel("psi")[3] = 1.0f;
  write_exr(f, psi);
  CHECK(part_channels(Imf::MultiPartInputFile(f.c_str()).header(0)) == std::vector<std::string>{"psi"});
  check_same(read_exr(f), psi);

  // An image with its own Y keeps it: nothing is marked, nothing dropped.
  Image own(2, 2);
  own.add_channel("medium")[0] = 1.0f;
  own.add_channel("Y")[0] = 7.0f;
  write_exr(f, own);
  const Image back = read_exr(f);
  check_same(back, own);
  CHECK(back.channel("Y")[0] == 7.0f);
}

TEST_CASE("EXR: every lossless compression keeps every bit in both parts", "[image]") {
  const Image img = sample_image();
  for (auto c : {ExrCompression::none, ExrCompression::rle, ExrCompression::zips, ExrCompression::zip,
                 ExrCompression::piz}) {
    INFO(to_string(c));
    ExrCompression parsed{};
    REQUIRE(parse_exr_compression(to_string(c), parsed));
    CHECK(parsed == c);
    ExrLayout layout;
    layout.image = layout.state = c;
    const auto bytes = encode_exr(img, "mem.exr", layout);
    check_same(decode_exr(byte_view(bytes), "mem.exr"), img);
  }
  ExrCompression unused{};
  CHECK_FALSE(parse_exr_compression("b44", unused));  // lossy: not offered
}

TEST_CASE("EXR: files of the old single-part layout read as before", "[image]") {
  test::TempDir dir("exrold");
  const Image img = sample_image();
  const std::string f = dir.file("old.exr");
  write_old_layout(f, img);
  REQUIRE(Imf::MultiPartInputFile(f.c_str()).parts() == 1);
  const Image back = read_exr(f);
  check_same(back, img);
  CHECK(back.channels == oiio_order(img.channels));
  CHECK(back.meta.count("DateTime") == 0);  // only beamshaft: attributes are metadata
  // Rewritten in the new layout, the same Image again (a resumed cache file).
  write_exr(f, back);
  check_same(read_exr(f), img);

  // A Y without the writer's mark is an ordinary channel.
  Image withy(2, 3);
  withy.add_channel("medium")[0] = 1.0f;
  withy.add_channel("Y")[5] = 3.0f;
  write_old_layout(f, withy);
  check_same(read_exr(f), withy);
}

TEST_CASE("EXR: truncated and corrupt files fail with the file's name, never a crash", "[image]") {
  test::TempDir dir("exrcut");
  Image img = sample_image();
  img.meta.erase("long");  // so that the headers are a good part of the file
  write_exr(dir.file("whole.exr"), img);
  const std::string whole = slurp(dir.file("whole.exr"));
  REQUIRE(whole.size() > 1000);
  const std::string f = dir.file("cut.exr");
  // Cut inside the magic, the headers, the chunk tables, part 0's and part 1's pixels, the last byte.
  for (size_t keep : {size_t{3}, size_t{40}, size_t{300}, whole.size() / 3, whole.size() / 2, whole.size() * 9 / 10,
                      whole.size() - 1}) {
    INFO("kept " << keep << " of " << whole.size() << " bytes");
    dir.write("cut.exr", whole.substr(0, keep));
    test::check_read_refused(f);
  }
  // One byte at a time flipped, over the whole file: an error naming the
  // file, or (a flip in pixel data or an attribute's text) a successful read;
  // never a crash (the ASan build and the fuzz target look closer).
  int errors = 0;
  for (size_t at = 0; at < whole.size(); at += (at < 2000 ? 7 : 61)) {
    std::string bad = whole;
    bad[at] = static_cast<char>(bad[at] ^ 0x5a);
    dir.write("cut.exr", bad);
    try {
      (void)read_exr(f);
    } catch (const InputError& e) {
      ++errors;
      CHECK(std::string(e.what()).find(f) != std::string::npos);
    }
  }
  CHECK(errors > 0);
}
