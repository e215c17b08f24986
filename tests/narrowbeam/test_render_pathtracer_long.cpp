// `single` against the path tracer's single-scattering channel (helper pt's
// bs::pt::make_pathtracer_method, channel "single" + "single.var"), per-pixel
// z-test with Sidak correction (tests/support/stats.h). The path tracer
// averages each pixel's footprint while `single` samples its centre; the
// scene is smooth on the pixel scale (wide beam, 1.25 deg pixels) so that the
// difference (~1e-5 relative) is far below the Monte Carlo error.
#include <catch2/catch.hpp>

#include "pathtracer/pathtracer_method.h"
#include "render/renderer.h"
#include "render_test_scenes.h"
#include "support/stats.h"

using namespace bs;

TEST_CASE("single agrees with the path tracer's single-scattering channel", "[render][single][pathtracer][long]") {
  nlohmann::json j = nb::test::side_scene(16, 12);
  j["beams"][0]["B_l"] = 0.3;
  j["phase"] = {{"type", "henyey_greenstein"}, {"g", 0.3}};
  j["medium"] = {{"sigma_t", 0.5}, {"albedo", 0.8}};
  j["camera"]["fov_deg"] = 15;
  j["camera"]["position"] = {-1, 0, 4};
  j["camera"]["look_at"] = {-2, 0, 0};
  const Scene s = nb::test::make(j, {"narrowbeam.axis_length=100"});
  RunSettings rs = nb::test::quiet(1024);
  rs.seed = 11;
  const RunResult pt = bs::pt::make_pathtracer_method()->run(s, rs);
  const RunResult ss = nb::make_render_method("single")->run(s, nb::test::quiet());
  const auto& x = pt.out.channel("single");
  const auto& v = pt.out.channel("single.var");
  const auto& e = ss.out.channel("medium");
  std::vector<double> xd(x.begin(), x.end()), se, ed(e.begin(), e.end());
  for (float q : v) se.push_back(std::sqrt(std::max(0.0f, q)));
  const bs::test::ZTestResult r = bs::test::z_test(xd, se, ed);
  INFO(r.message << " worst z " << r.worst_z << " of threshold " << r.threshold << " over " << r.tested);
  CHECK(r.tested > xd.size() / 2);
  CHECK(r.pass);
}
