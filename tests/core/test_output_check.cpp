// Non-finite output (issue 16 item 14, core/util/output_check.h): a NaN or an
// infinity in any channel is counted per channel, the image goes to
// "<out>.nonfinite.exr", the regular output is not written (an old one stays),
// and the error names the count and the channel. And one of its causes in
// core: an exponential density of scale height 1e-300 overflows to +inf
// below its reference height, and its column there was inf * 0 = NaN.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "core/physics/density.h"
#include "core/util/fileio.h"
#include "core/util/image.h"
#include "core/util/output_check.h"
#include "tmpdir.h"

using namespace bs;
namespace fs = std::filesystem;

TEST_CASE("non-finite values are counted per channel and named", "[output_check]") {
  Image img(4, 3);
  auto& a = img.add_channel("medium");
  auto& b = img.add_channel("medium.var");
  auto& c = img.add_channel("single");
  a[0] = std::nanf("");
  a[5] = std::numeric_limits<float>::infinity();
  c[11] = -std::numeric_limits<float>::infinity();
  b[3] = 1e30f;  // large is finite
  const auto bad = nonfinite_channels(img);
  REQUIRE(bad.size() == 2);
  CHECK(bad[0] == std::pair<std::string, size_t>{"medium", 2});
  CHECK(bad[1] == std::pair<std::string, size_t>{"single", 1});
  CHECK(nonfinite_path("a/b/psi.exr") == "a/b/psi.nonfinite.exr");
  CHECK(nonfinite_path("out") == "out.nonfinite.exr");
}

TEST_CASE("a non-finite image is written only as .nonfinite.exr; the old output stays", "[output_check]") {
  test::TempDir dir("nonfinite");
  const std::string out = dir.file("render.exr");
  atomic_write_text(out, "old output");
  Image img(5, 2);
  img.add_channel("medium")[7] = std::nanf("");
  try {
    require_finite_output(img, out);
    FAIL("no error");
  } catch (const NonFiniteOutput& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find("1 of 10 values of channel 'medium'") != std::string::npos);
    CHECK(m.find(dir.file("render.nonfinite.exr")) != std::string::npos);
  }
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK(ss.str() == "old output");
  const Image debug = read_exr(dir.file("render.nonfinite.exr"));
  CHECK(std::isnan(debug.channel("medium")[7]));
  // A finite image passes and writes nothing.
  Image fine(5, 2);
  fine.add_channel("medium")[3] = 2.0f;
  fs::remove(dir.file("render.nonfinite.exr"));
  CHECK_NOTHROW(require_finite_output(fine, out));
  CHECK(!fs::exists(dir.file("render.nonfinite.exr")));
}

TEST_CASE("exponential density of scale height 1e-300: the column is +inf or finite, never NaN", "[output_check][medium]") {
  DensityProfile d;
  d.kind = DensityProfile::Kind::Exponential;
  d.rho0 = 1.0;
  d.h_ref = 0.0;
  d.scale_height = 1e-300;
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int infinite = 0;
  for (int i = 0; i < 2000; ++i) {
    const double h0 = u(g), mu = u(g), dt = 3 * (u(g) + 1);
    const double c = d.column(h0, mu, dt);
    INFO("h0 " << h0 << " mu " << mu << " dt " << dt);
    REQUIRE(!std::isnan(c));
    CHECK(c >= 0);
    // Below h_ref the density is beyond any double: a ray that gets there has
    // an infinite column; one that stays above has none.
    const double h1 = h0 + mu * dt;
    if (std::min(h0, h1) < -1e-12) CHECK(std::isinf(c));
    if (std::min(h0, h1) > 1e-12) CHECK(c == 0);
    infinite += std::isinf(c);
  }
  CHECK(infinite > 500);
  CHECK(!std::isnan(d.column(-0.5, 0.0, 1.0)));  // along the layers, inside the infinite part
  CHECK(std::isinf(d.column(-0.5, 0.0, 1.0)));
}
