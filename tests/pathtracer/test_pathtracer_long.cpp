// Longer statistical checks of the path tracer (label "long": run before
// resolving an issue, not in the default run).
#include <catch2/catch.hpp>

#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;
using nlohmann::json;

namespace {

void agree(const Image& a, const Image& b, const std::string& ch, const std::string& what) {
  const auto z = bs::test::z_test(ptt::chan(a, ch), ptt::se_of(a, ch), ptt::chan(b, ch), ptt::se_of(b, ch), 1e-3,
                                  1e-20);  // values far below any signal carry no usable variance in float
  INFO(what << " [" << ch << "]: " << z.message);
  CHECK(z.pass);
  double sa = 0, sb = 0, va = 0, vb = 0;
  for (size_t i = 0; i < a.channel(ch).size(); ++i) {
    sa += a.channel(ch)[i], sb += b.channel(ch)[i];
    va += a.channel(ch + ".var")[i], vb += b.channel(ch + ".var")[i];
  }
  INFO(what << " [" << ch << "] sums " << sa << " vs " << sb << " +- " << std::sqrt(va + vb));
  CHECK(std::abs(sa - sb) <= 3.9 * std::sqrt(va + vb));
}

}  // namespace

TEST_CASE("fog and surfaces: baseline and full estimator agree per channel", "[pathtracer][long]") {
  const json j = {{"medium", {{"sigma_t", 0.4}, {"albedo", 0.9}}},
                  {"phase", {{"type", "gaussian"}, {"B", 0.2}}},
                  {"beams", json::array({{{"position", {-3, 1.5, 0}}, {"direction", {1, -0.4, 0}}, {"B_l", 0.05}}})},
                  {"geometry", json::array({{{"type", "plane"}, {"point", {0, -1, 0}}, {"normal", {0, 1, 0}}, {"albedo", 0.5}},
                                            {{"type", "box"}, {"min", {-0.3, -1, -0.3}}, {"max", {0.3, 0.2, 0.3}}, {"albedo", 0.4}}})},
                  {"camera", {{"position", {0, 1, 5}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov_deg", 50}, {"width", 12}, {"height", 9}}}};
  const Scene sc = ptt::scene_from(j);
  PathTracerOptions full, base;
  // The baseline: camera paths alone (distance sampling with next-event
  // estimation and equiangular points, dist+eq; no light subpaths, pool,
  // groups or roulette on connections). Not distance sampling alone (dist,
  // as until pt-5): its multiple scattering has unbounded variance here
  // (next-event estimation at vertices near the source inside the fog), so
  // its error bars hold only as well as its seed's draw. Its pixel 25 was
  // 0.00265 +- 0.00018 at 16384 spp and 0.00277 +- 0.00011 at 65536, where
  // dist+eq gives 0.00334 +- 0.00020, pt-2's estimator 0.00354 +- 0.00006
  // and the full one 0.00339-0.00354 (pt-5 and pt-6, several seeds); its
  // pixel 6 was 0.00087 +- 0.00005 at 16384 spp against 0.00115-0.00124.
  set_strategies(base, "dist+eq");
  base.join_thinning = 0;
  const Image a = ptt::render(sc, full, 4096, 1).out;
  const Image b = ptt::render(sc, base, 32768, 2).out;
  for (const std::string ch : {"total", "medium", "surface", "single", "multiple"}) agree(a, b, ch, "full vs dist+eq");
  // Resampled joins (join_resample.h; off by auto) against the full
  // estimator without them (another seed).
  PathTracerOptions ris = full;
  ris.join_candidates = 8;
  const Image c = ptt::render(sc, ris, 4096, 3).out;
  for (const std::string ch : {"total", "medium", "surface", "single", "multiple"})
    agree(c, a, ch, "full with resampled joins vs full");
}

TEST_CASE("narrow beams: the estimate does not drift as B_l goes to 0", "[pathtracer][long]") {
  json j = {{"medium", {{"sigma_t", 0.6}, {"albedo", 0.9}}},
            {"phase", {{"type", "henyey_greenstein"}, {"g", 0.5}}},
            {"beams", json::array({{{"position", {-4, 0.2, -0.5}}, {"direction", {1, 0, 0.1}}, {"B_l", 0.0}}})},
            {"camera", {{"position", {0.5, 0, 4}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov_deg", 45}, {"width", 10}, {"height", 8}}}};
  const Image pencil = ptt::render(ptt::scene_from(j), PathTracerOptions{}, 2048, 1).out;
  // Below 1e-7 the Gaussian tails vanish (B_l = 1e-5 still puts a physical 1e-16 into pixels the pencil
  // leaves exactly 0, which the z-test would flag).
  for (double B_l : {1e-7, 1e-9}) {
    j["beams"][0]["B_l"] = B_l;
    const Image narrow = ptt::render(ptt::scene_from(j), PathTracerOptions{}, 2048, 2).out;
    for (const std::string ch : {"single", "multiple"}) agree(pencil, narrow, ch, "pencil vs B_l " + std::to_string(B_l));
  }
}
