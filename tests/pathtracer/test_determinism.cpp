// Output is a pure function of (scene, options, seed, passes): the same for
// any thread count, and a resumed or interrupted-then-resumed run equals the
// uninterrupted one bit for bit (through an EXR round trip).
#include <catch2/catch.hpp>

#include <filesystem>

#include "core/util/error.h"
#include "core/util/interrupt.h"
#include "pt_test_util.h"

using namespace bs;
using namespace bs::pt;
using nlohmann::json;

namespace {

json scene_json() {
  // Two beams (one a pencil) and geometry, so that every code path runs.
  return {{"medium", {{"sigma_t", 0.5}, {"albedo", 0.9}}},
          {"phase", {{"type", "gaussian"}, {"B", 0.1}}},
          {"beams", json::array({{{"position", {-3, 0.5, 0}}, {"direction", {1, -0.2, 0}}, {"B_l", 0.01}},
                                 {{"position", {3, 0.5, -1}}, {"direction", {-1, -0.3, 0}}, {"B_l", 0.0}, {"power", 0.5}}})},
          {"geometry", json::array({{{"type", "plane"}, {"point", {0, -1, 0}}, {"normal", {0, 1, 0}}, {"albedo", 0.6}},
                                    {{"type", "box"}, {"min", {-0.5, -1, -0.5}}, {"max", {0.5, 0, 0.5}}, {"albedo", 0.3}}})},
          {"camera",
           {{"position", {0, 1, 6}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov_deg", 60}, {"width", 64}, {"height", 48}}}};
}

void same(const Image& a, const Image& b) {
  REQUIRE(a.channels == b.channels);
  for (const auto& c : a.channels) {
    const auto& x = a.channel(c);
    const auto& y = b.channel(c);
    size_t bad = 0;
    for (size_t i = 0; i < x.size(); ++i)
      if (x[i] != y[i]) {
        if (bad == 0) UNSCOPED_INFO("channel " << c << " first differs at " << i << ": " << x[i] << " vs " << y[i]);
        ++bad;
      }
    INFO("channel " << c << ": " << bad << " values differ");
    CHECK(bad == 0);
  }
  CHECK(a.meta.at("samples") == b.meta.at("samples"));
}

}  // namespace

TEST_CASE("bit-identical for 1 and 2 threads", "[pathtracer][determinism]") {
  const Scene sc = ptt::scene_from(scene_json());
  const PathTracerOptions o;
  const RunResult a = ptt::render(sc, o, 12, 5, 1);
  const RunResult b = ptt::render(sc, o, 12, 5, 2);
  same(a.out, b.out);
  double sum = 0;
  for (float v : a.out.channel("surface")) sum += v;
  CHECK(sum > 0);  // the scene exercises the surface paths
}

TEST_CASE("resume through an EXR equals the uninterrupted run", "[pathtracer][determinism]") {
  const Scene sc = ptt::scene_from(scene_json());
  const PathTracerOptions o;
  const RunResult part = ptt::render(sc, o, 10, 5);
  const std::string path = std::string(BS_BINARY_DIR) + "/pt_resume_test.exr";
  write_exr(path, part.out);
  const Image back = read_exr(path);
  std::filesystem::remove(path);
  const RunResult resumed = ptt::render(sc, o, 20, 5, 2, &back);
  const RunResult whole = ptt::render(sc, o, 20, 5);
  same(resumed.out, whole.out);
  // A different seed is refused, not silently mixed.
  CHECK_THROWS_AS(ptt::render(sc, o, 20, 6, 2, &back), InputError);
}

TEST_CASE("an interrupted run keeps its true sample count and resumes to the same result",
          "[pathtracer][determinism]") {
  const Scene sc = ptt::scene_from(scene_json());
  PathTracerOptions o;
  int rounds = 0;
  o.checkpoint_seconds = 1e-12;  // called after every round
  o.checkpoint = [&](const Image&) {
    if (++rounds == 2) set_interrupted(true);
  };
  const RunResult cut = ptt::render(sc, o, 40, 5);
  set_interrupted(false);
  CHECK(cut.interrupted);
  REQUIRE(cut.samples_done > 0);
  REQUIRE(cut.samples_done < 40);
  CHECK(cut.out.meta.at("samples") == std::to_string(cut.samples_done));
  const PathTracerOptions plain;
  same(cut.out, ptt::render(sc, plain, cut.samples_done, 5).out);
  same(ptt::render(sc, plain, 40, 5, 2, &cut.out).out, ptt::render(sc, plain, 40, 5).out);
}
