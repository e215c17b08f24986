// EXR write/read round trip with channels and metadata; atomic writes never
// leave a partial file (or a temporary) behind.
#include <catch2/catch.hpp>

#include <cstring>
#include <fstream>
#include <sstream>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/image.h"
#include "exr_refusal.h"
#include "tmpdir.h"

using namespace bs;
namespace fs = std::filesystem;

using bs::test::listing;
using bs::test::slurp;

TEST_CASE("EXR round trip keeps channels, orientation, values and metadata", "[image]") {
  test::TempDir dir("exr");
  Image img(7, 5);  // not square: catches a transposed read
  auto& a = img.add_channel("total");
  auto& v = img.add_channel("total.var");
  auto& c = img.add_channel("psi");
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) {
      const size_t i = static_cast<size_t>(y) * 7 + x;
      a[i] = static_cast<float>(x + 100 * y);
      v[i] = 1e-30f * static_cast<float>(i + 1);  // tiny values survive (float32, lossless ZIP)
      c[i] = i == 3 ? std::numeric_limits<float>::infinity() : -0.5f * static_cast<float>(i);
    }
  img.meta["scene"] = R"({"medium": {"sigma_t": 1}})";
  img.meta["seed"] = "42";
  img.meta["method"] = "unit-test";
  img.meta["wall_time_s"] = "0.125";
  CHECK_THROWS(img.add_channel("psi"));  // duplicate
  const std::string f = dir.file("out.exr");
  write_exr(f, img);
  CHECK(listing(dir.path()) == std::vector<std::string>{"out.exr"});  // no temporary left
  const Image r = read_exr(f);
  CHECK(r.width == 7);
  CHECK(r.height == 5);
  REQUIRE(r.channels.size() == 3);
  for (const char* name : {"total", "total.var", "psi"}) {
    INFO(name);
    REQUIRE(r.channel_index(name) >= 0);
    CHECK(r.channel(name) == img.channel(name));  // bit-exact floats
  }
  CHECK(r.channel_index("nope") == -1);
  CHECK_THROWS(r.channel("nope"));
  for (const auto& [k, val] : img.meta) {
    INFO(k);
    REQUIRE(r.meta.count(k) == 1);
    CHECK(r.meta.at(k) == val);
  }
}

TEST_CASE("EXR read refuses missing and corrupt files with the file name", "[image]") {
  test::TempDir dir("exrbad");
  for (const std::string& text : {std::string(), std::string("not an exr at all"), std::string("\x76\x2f\x31\x01", 4)}) {
    const std::string f = dir.write("bad.exr", text);
    try {
      (void)read_exr(f);
      FAIL("no error");
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).find(f) != std::string::npos);
    }
  }
  CHECK_THROWS_AS(read_exr(dir.file("absent.exr")), InputError);
}

namespace {
// A real EXR whose header claims a data window of `w` x `h` pixels: the
// dataWindow attribute's box2i (xmin, ymin, xmax, ymax) is rewritten in place.
std::string exr_claiming(const test::TempDir& dir, int w, int h) {
  Image img(6, 4);
  auto& a = img.add_channel("medium");
  auto& b = img.add_channel("medium.var");
  for (size_t i = 0; i < a.size(); ++i) a[i] = b[i] = static_cast<float>(i);
  const std::string f = dir.file("claim.exr");
  write_exr(f, img);
  std::string bytes = slurp(f);
  const std::string key("dataWindow\0box2i\0", 17);
  const size_t at = bytes.find(key);
  REQUIRE(at != std::string::npos);
  const int32_t box[4] = {0, 0, w - 1, h - 1};
  std::memcpy(&bytes[at + key.size() + 4], box, sizeof box);  // after the int32 attribute size
  return dir.write("claim.exr", bytes);
}
}  // namespace

TEST_CASE("EXR read refuses oversized headers before allocating, and corrupt pixels cleanly", "[image]") {
  test::TempDir dir("exrhuge");
  // The fuzzer's find: 6684678 x 9 pixels made OpenImageIO ask for 13.7 GB.
  // Too wide is refused from the header alone (by OpenEXR's own size limit,
  // set to kMaxExrSide, or by read_exr's scanline bound).
  for (auto [w, h] : {std::pair{6684678, 9}, std::pair{20001, 1}, std::pair{1 << 19, 4}}) {
    INFO(w << " x " << h);
    try {
      (void)read_exr(exr_claiming(dir, w, h));
      FAIL("no error");
    } catch (const InputError& e) {
      INFO(e.what());
      const std::string msg = e.what();
      CHECK(msg.find(dir.file("claim.exr")) != std::string::npos);
      CHECK((msg.find("unusable size") != std::string::npos || msg.find("exceeds the maximum") != std::string::npos));
    }
  }
  // More rows than the file holds chunks for: OpenEXR (at open, for the chunk
  // table) or the decoder (on the missing chunks) fails, naming the file.
  for (auto [w, h] : {std::pair{9, 6684678}, std::pair{20000, 20000}, std::pair{6, 40}}) {
    INFO(w << " x " << h);
    const std::string f = exr_claiming(dir, w, h);
    test::check_read_refused(f);
  }
  // The unpatched claim still reads back.
  const Image ok = read_exr(exr_claiming(dir, 6, 4));
  CHECK(ok.channel("medium.var")[23] == 23.0f);
}

TEST_CASE("PNG preview is written atomically", "[image]") {
  test::TempDir dir("png");
  Image img(4, 3);
  auto& a = img.add_channel("medium");
  for (size_t i = 0; i < a.size(); ++i) a[i] = static_cast<float>(i);
  write_png_preview(dir.file("p.png"), img, "medium");
  CHECK(listing(dir.path()) == std::vector<std::string>{"p.png"});
  CHECK(fs::file_size(dir.file("p.png")) > 0);
}

TEST_CASE("atomic_write leaves no partial file on exception", "[fileio]") {
  test::TempDir dir("atomic");
  const std::string f = dir.file("result.exr");
  // Fresh name: a writer that fails half way leaves nothing at all.
  std::string tmp_seen;
  CHECK_THROWS_AS(atomic_write(f,
                               [&](const std::string& tmp) {
                                 tmp_seen = tmp;
                                 std::ofstream(tmp) << "half of the data";
                                 throw std::runtime_error("disk full");
                               }),
                  std::runtime_error);
  CHECK(fs::path(tmp_seen).parent_path() == fs::path(f).parent_path());  // same folder: rename is atomic
  CHECK(fs::path(tmp_seen).extension() == ".exr");  // writers choose the format from it
  CHECK(tmp_seen != f);
  CHECK(listing(dir.path()).empty());
  // Existing file: a failed rewrite leaves the old content untouched.
  atomic_write_text(f, "version 1");
  CHECK(slurp(f) == "version 1");
  CHECK_THROWS(atomic_write(f, [&](const std::string& tmp) {
    std::ofstream(tmp) << "version 2, trunc";
    throw std::runtime_error("killed");
  }));
  CHECK(slurp(f) == "version 1");
  CHECK(listing(dir.path()) == std::vector<std::string>{"result.exr"});
  // Success replaces it.
  atomic_write_text(f, "version 2");
  CHECK(slurp(f) == "version 2");
  CHECK(listing(dir.path()) == std::vector<std::string>{"result.exr"});
  // A failing EXR write (unwritable channel data: none) leaves nothing either.
  Image empty(0, 0);
  CHECK_THROWS(write_exr(dir.file("empty.exr"), empty));
  CHECK(listing(dir.path()) == std::vector<std::string>{"result.exr"});
}

TEST_CASE("check_writable and read_text_file refuse bad paths before work", "[fileio]") {
  test::TempDir dir("paths");
  CHECK_NOTHROW(check_writable(dir.file("x.exr")));
  CHECK(listing(dir.path()).empty());  // the probe is removed
  CHECK_THROWS_AS(check_writable(dir.file("no/such/folder/x.exr")), InputError);
  CHECK_THROWS_AS(check_writable(dir.path().string()), InputError);
  CHECK_THROWS_AS(check_writable(""), InputError);
  CHECK_THROWS_AS(read_text_file(dir.file("absent.txt")), InputError);
  CHECK(read_text_file(dir.write("t.txt", std::string("a\0b", 3))) == std::string("a\0b", 3));
  CHECK(directory_of("a/b/c.json") == "a/b");
  CHECK(directory_of("c.json") == ".");
}
