// A density layer thinner than any step (issue 16, item 14): an exponential
// density of scale height 1e-300 across the beam is rho = 0 above the beam's
// plane and inf below it. The camera sits on that plane, so each downward
// ray meets an opaque layer at the camera whose in-scattering tends to
// albedo * f(camera) (int sigma_s rho T dt = albedo (1 - T)), and nothing
// else. Before the fix `proposed` gave rho T = inf * 0 = NaN there.
#include <catch2/catch.hpp>
#include <cmath>

#include "render/renderer.h"
#include "render_test_scenes.h"

using namespace bs;
using namespace bs::nb;

namespace {

std::vector<float> render_with_scale_height(double H) {
  nlohmann::json j = test::side_scene(10, 8);
  j["medium"]["density"] = {{"type", "exponential"}, {"axis", {0, 1, 0}}, {"rho0", 1.0}, {"scale_height", H}};
  return make_render_method("proposed")->run(test::make(j), test::quiet(64)).out.channel("medium");
}

}  // namespace

TEST_CASE("proposed: a scale height of 1e-300 gives the thin-layer limit, not NaN", "[render][extreme][stiff]") {
  const std::vector<float> stiff = render_with_scale_height(1e-300);
  // The limit converges linearly in H (measured: the largest pixel difference
  // to H = 1e-300 is 1.4e-4 of the peak at H = 1e-5, 1.4e-7 at H = 1e-8).
  const std::vector<float> thin = render_with_scale_height(1e-8);
  REQUIRE(stiff.size() == thin.size());
  double peak = 0;
  for (float v : thin) peak = std::max(peak, static_cast<double>(v));
  REQUIRE(peak > 0);  // the limit is not zero: the layer at the camera scatters
  int bad = 0;
  double worst = 0;
  for (size_t k = 0; k < stiff.size(); ++k) {
    bad += !(std::isfinite(stiff[k]) && stiff[k] >= 0);
    worst = std::max(worst, std::abs(static_cast<double>(stiff[k]) - thin[k]));
  }
  INFO("non-finite or negative pixels " << bad << ", largest difference " << worst << " of peak " << peak);
  CHECK(bad == 0);
  CHECK(worst <= 1e-6 * peak);
}
