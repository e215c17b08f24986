// Estimator agreement: the last-vertex strategies, and the techniques of
// path_mis.h, are independent unbiased estimators of the same image, so each
// pair must agree pixel by pixel within their combined standard errors
// (Sidak-corrected z-test), and so must light tracing of a pencil beam and
// camera paths toward a Gaussian beam of vanishing width.
#include <catch2/catch.hpp>

#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;
using nlohmann::json;

namespace {

json scene_json(double B_l) {
  return {{"medium", {{"sigma_t", 0.8}, {"albedo", 0.9}}},
          {"phase", {{"type", "henyey_greenstein"}, {"g", 0.6}}},
          {"beams", json::array({{{"position", {-4, 0.3, -0.5}}, {"direction", {1, 0, 0.1}}, {"B_l", B_l}}})},
          {"camera",
           {{"position", {0.5, 0, 4}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov_deg", 45}, {"width", 8}, {"height", 6}}}};
}

struct Run {
  std::string name;
  Image img;
};

Run run(const Scene& sc, const std::string& strategies, uint64_t spp, uint64_t seed) {
  PathTracerOptions o;
  set_strategies(o, strategies);
  return {strategies, ptt::render(sc, o, spp, seed).out};
}

void agree(const Run& a, const Run& b, const std::string& channel) {
  const auto z = bs::test::z_test(ptt::chan(a.img, channel), ptt::se_of(a.img, channel), ptt::chan(b.img, channel),
                                  ptt::se_of(b.img, channel), 1e-3, 1e-20);
  INFO(a.name << " vs " << b.name << " [" << channel << "]: " << z.message);
  CHECK(z.pass);
  CHECK(z.tested > 0);
}

double rel_noise(const Image& img, const std::string& ch) {
  double s = 0, v = 0;
  for (size_t i = 0; i < img.channel(ch).size(); ++i) s += img.channel(ch)[i], v += img.channel(ch + ".var")[i];
  return std::sqrt(v) / s;
}

}  // namespace

TEST_CASE("strategies agree: dist, eq, bp, line, full", "[pathtracer][agreement]") {
  const Scene sc = ptt::scene_from(scene_json(0.02));
  const Run full = run(sc, "full", 512, 1);
  const Run dist = run(sc, "dist", 2048, 2);
  const Run eq = run(sc, "eq", 1024, 3);
  const Run bp = run(sc, "bp", 1024, 4);
  const Run line = run(sc, "bp+line", 512, 5);
  // Single scattering only: with the source inside an unbounded medium the
  // camera paths' multiple scattering has infinite variance (NEE's 1/s^2 at
  // the source; their error bars shrink long before their mean converges, so
  // a z-test of it is not sound). The whole-path MIS test below covers
  // multiple scattering where every technique has finite variance.
  agree(full, dist, "single");
  agree(full, eq, "single");
  agree(full, bp, "single");
  agree(eq, bp, "single");
  agree(line, dist, "single");
  // The estimator earns its keep: lower noise per path than plain distance sampling.
  CHECK(rel_noise(full.img, "total") * std::sqrt(512.0) < rel_noise(dist.img, "total") * std::sqrt(2048.0));
  // No surfaces: all of it is medium.
  CHECK(ptt::chan(full.img, "medium") == ptt::chan(full.img, "total"));
}

TEST_CASE("pencil beam by light tracing equals the limit of a narrow Gaussian beam", "[pathtracer][agreement]") {
  // B_l = 1e-8 spreads the beam by 1e-4 rad, far below a pixel: the images
  // agree to O(B_l) while the two are computed by disjoint code paths
  // (splat.cpp + beam-line connections vs camera-side segment strategies).
  const Run pencil = run(ptt::scene_from(scene_json(0.0)), "full", 256, 11);
  const Run narrow = run(ptt::scene_from(scene_json(1e-8)), "full", 256, 12);
  for (const std::string ch : {"total", "single", "multiple"}) agree(pencil, narrow, ch);
  // Light tracing keeps the single scattering of the pencil beam smooth.
  CHECK(rel_noise(pencil.img, "single") < 0.01);
  CHECK(rel_noise(narrow.img, "single") < 0.05);  // camera-side strategies alone: ~0.5
}

TEST_CASE("whole-path MIS: camera paths alone equal camera paths with light tracing and joins",
          "[pathtracer][agreement]") {
  // Source and camera outside a slab, so that every technique has finite
  // variance; Russian roulette from the first event and a depth cap, so that
  // the shares are tested where the techniques' path sets and densities differ.
  const Scene sc = ptt::mis_slab_scene();
  for (const int max_depth : {4, 1024}) {
    auto go = [&](const std::string& st, uint64_t spp, uint64_t seed) {
      PathTracerOptions o;
      set_strategies(o, st);
      o.rr_depth = 1;
      o.max_depth = max_depth;
      return Run{st + " depth " + std::to_string(max_depth), ptt::render(sc, o, spp, seed).out};
    };
    const Run cam = go("dist+eq", 4096, 21);
    const Run lt = go("dist+eq+lt", 1024, 22);
    const Run join = go("dist+eq+join", 1024, 23);
    const Run all = go("dist+eq+lt+join", 1024, 24);
    for (const Run* r : {&lt, &join, &all}) agree(cam, *r, "multiple");
    agree(lt, join, "multiple");
    // The light-side techniques earn their keep on multiple scattering.
    CHECK(rel_noise(all.img, "multiple") < rel_noise(cam.img, "multiple") * 2);  // 1/4 the paths
  }
}
