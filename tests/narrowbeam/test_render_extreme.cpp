// The extreme cases of the theory issue, rendered by all three renderers: no
// NaN or Inf pixels and no negative radiance; plus thread-count determinism
// and the geometry cut (a wall across the beam darkens what lies behind it).
#include <catch2/catch.hpp>
#include <cmath>

#include "core/util/parallel.h"
#include "render/renderer.h"
#include "render_test_scenes.h"

using namespace bs;
using namespace bs::nb;

namespace {

void check_finite_nonnegative(const Scene& s, const std::string& what) {
  for (const std::string& m : render_method_names()) {
    const RunResult r = make_render_method(m)->run(s, test::quiet(m == "proposed" ? 32 : 0));
    for (const std::string c : {"medium", "single", "multiple"}) {
      const std::vector<float>& v = r.out.channel(c);
      int bad = 0;
      for (float x : v) bad += !(std::isfinite(x) && x >= 0);
      INFO(what << ": " << m << " channel " << c);
      CHECK(bad == 0);
    }
  }
}

nlohmann::json small() { return test::side_scene(10, 8); }

// small() seen from `position` towards `look_at` (the camera's own when null).
Scene small_from(const nlohmann::json& position, const nlohmann::json& look_at = nullptr) {
  nlohmann::json j = small();
  j["camera"]["position"] = position;
  if (!look_at.is_null()) j["camera"]["look_at"] = look_at;
  return test::make(j);
}

}  // namespace

TEST_CASE("renderers: extreme cases give finite, non-negative radiance", "[render][extreme]") {
  SECTION("camera on the beam axis, in front of the source, looking back at it") {
    check_finite_nonnegative(small_from({2, 0, 0}, {-4, 0, 0}), "on axis, looking at the source");
  }
  SECTION("camera on the beam axis looking along the beam") {
    check_finite_nonnegative(small_from({-2, 0, 0}, {4, 0, 0}), "on axis, looking along");
  }
  SECTION("camera inside the boundary tube, off axis") {
    check_finite_nonnegative(small_from({0, 0.05, 0.02}), "inside the tube");
  }
  SECTION("beam pointing at the camera") {
    nlohmann::json j = small();
    j["beams"][0]["direction"] = {4, 0, 8};
    check_finite_nonnegative(test::make(j), "beam at the camera");
  }
  SECTION("camera at the source") { check_finite_nonnegative(small_from({-4, 0, 0}, {0, 0, 0}), "camera at the source"); }
  SECTION("pencil beam, wide beam, wide phase, thick and thin media") {
    check_finite_nonnegative(test::make(small(), {"beams.0.B_l=0"}), "pencil beam");
    check_finite_nonnegative(test::make(small(), {"beams.0.B_l=2"}), "wide beam");
    check_finite_nonnegative(test::make(small(), {"phase.B=0.5"}), "wide phase");
    check_finite_nonnegative(test::make(small(), {"phase.B=1e-8"}), "needle phase");
    check_finite_nonnegative(test::make(small(), {"medium.sigma_t=30"}), "optically thick");
    check_finite_nonnegative(test::make(small(), {"medium.sigma_t=1e-4"}), "optically thin");
    check_finite_nonnegative(test::make(small(), {"medium.albedo=1"}), "no absorption");
    check_finite_nonnegative(test::make(small(), {"medium.albedo=0"}), "no scattering");
  }
  SECTION("layered media: exponential density across the beam, a slab the beam leaves") {
    nlohmann::json j = small();
    j["medium"]["density"] = {{"type", "exponential"}, {"axis", {0, 1, 0}}, {"rho0", 1.0}, {"scale_height", 0.5}};
    check_finite_nonnegative(test::make(j), "exponential density");
    nlohmann::json k = small();
    k["medium"]["slab"] = {{"z0", -5.0}, {"z1", 0.0}};
    k["medium"]["density"] = {{"type", "constant"}, {"axis", {1, 0, 0}}};
    check_finite_nonnegative(test::make(k), "slab");
  }
  SECTION("fermi-eyges M2 and the literal P_MS reading") {
    check_finite_nonnegative(test::make(small(), {"narrowbeam.m2_variant=fermi-eyges", "narrowbeam.ms_phase=literal"}),
                             "fermi-eyges + literal");
  }
}

TEST_CASE("renderers: output does not depend on the thread count", "[render][determinism]") {
  const Scene s = test::make(test::side_scene(12, 9), {"narrowbeam.march=adaptive"});
  for (const std::string& m : render_method_names()) {
    std::vector<float> one, two;
    {
      ThreadLimit limit(1);
      one = make_render_method(m)->run(s, test::quiet(16)).out.channel("medium");
    }
    {
      ThreadLimit limit(2);
      two = make_render_method(m)->run(s, test::quiet(16)).out.channel("medium");
    }
    INFO(m);
    CHECK(one == two);
  }
}

TEST_CASE("renderers: a wall across the beam cuts it", "[render][geometry]") {
  // A black wall at x = 0 facing the source: behind it (x > 0) no beam light
  // is scattered. The camera sees both sides from above the wall's edge plane.
  nlohmann::json j = test::side_scene(24, 24);
  j["phase"]["B"] = 0.5;  // wide enough for single scattering to reach the side camera
  j["geometry"] = nlohmann::json::array({{{"type", "box"}, {"min", {0, -20, -20}}, {"max", {0.1, 20, 1}}, {"albedo", 0}}});
  const Scene s = test::make(j);
  nlohmann::json jo = test::side_scene(24, 24);
  jo["phase"]["B"] = 0.5;
  const Scene open = test::make(jo);
  for (const std::string m : {"proposed", "single"}) {
    const RunResult a = make_render_method(m)->run(s, test::quiet(32));
    const RunResult b = make_render_method(m)->run(open, test::quiet(32));
    // Right half of the image = the part of the beam beyond the wall.
    double cut = 0, full = 0;
    for (int y = 0; y < 24; ++y)
      for (int x = 14; x < 24; ++x) {
        cut += a.out.channel("medium")[y * 24 + x];
        full += b.out.channel("medium")[y * 24 + x];
      }
    const std::vector<float>& all = b.out.channel("medium");
    const double peak = *std::max_element(all.begin(), all.end());
    INFO(m << ": beyond the wall " << cut << " vs " << full << " without it (image peak " << peak << ")");
    CHECK(full > 1e-6 * peak);
    // What remains is beam light sent above the wall at wide angles (~5% for single).
    CHECK(cut < 0.2 * full + 1e-6 * peak);
  }
}

TEST_CASE("renderers: several beams add", "[render][beams]") {
  nlohmann::json one = test::side_scene(10, 8), other = test::side_scene(10, 8), both = test::side_scene(10, 8);
  const nlohmann::json b2 = {{"position", {2, -1, 0}}, {"direction", {-1, 0.3, 0}}, {"B_l", 0.02}, {"power", 0.5}};
  other["beams"] = nlohmann::json::array({b2});
  both["beams"].push_back(b2);
  for (const std::string& m : render_method_names()) {
    const auto run = [&](const nlohmann::json& j) {
      return make_render_method(m)->run(test::make(j, {"narrowbeam.march=adaptive"}), test::quiet(16)).out.channel("medium");
    };
    const std::vector<float> a = run(one), b = run(other), ab = run(both);
    double worst = 0;
    for (size_t i = 0; i < ab.size(); ++i)
      worst = std::max(worst, std::abs(ab[i] - (a[i] + b[i])) / (std::abs(ab[i]) + 1e-30));
    INFO(m << ": worst relative |I(a+b) - I(a) - I(b)| " << worst);
    CHECK(worst < 1e-5);  // float32 rounding of three images
  }
}
