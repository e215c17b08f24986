// The MIS weights of path_mis.h under join_thinning.h's roulette and the
// shared pool (join_pool.h), against camera paths alone. The roulette is
// applied after the balance heuristic (a weight 1/q on a kept connection),
// so every technique's share must still be computed from the densities
// without q, and from the sample counts actually used: light tracing's n_L is
// the pool's size, not light_paths per pixel. A technique whose share used
// other densities than the other techniques' view of it (q in its own
// density only, or the wrong n_L) makes the shares of a path sum to other
// than one: a bias that test_guiding_image.cpp's comparison with pt-2's
// estimator cannot see where both share the MIS code, nor where the pool's
// size equals the pixel count (its scenes' 48 pixels, pool 4096). Here the
// reference is the one technique that needs no MIS with light subpaths
// (camera paths, dist+eq, no roulette), and the combined estimators run with
// a roulette far stronger than the default (eps 0.5: most connections are
// kept with q << 1), a pool smaller than the pixel count and light_paths 2
// (n_L = 13, not 96), several subpaths per camera vertex. Test: per pixel
// (Sidak-corrected z-test) and the image sum (its own standard error, which
// counts the pixels' correlation through shared subpaths), fixed seeds.
#include <catch2/catch.hpp>

#include <cstdio>

#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;
using nlohmann::json;

namespace {

// The combined estimators' options: a strong roulette, a small pool, several
// subpaths per camera vertex, light_paths 2 (the guide, where on, well trained).
PathTracerOptions combined(const std::string& strategies) {
  PathTracerOptions o = ptt::agreement_options(strategies);
  o.join_pool_size = 13;
  o.join_subpaths = 3;
  o.light_paths = 2;
  o.join_thinning = 0.5;
  o.guide_paths = 300;
  return o;
}

}  // namespace

TEST_CASE("MIS under connection roulette and a small pool: all techniques equal camera paths alone",
          "[pathtracer][agreement]") {
  const Scene sc = ptt::mis_slab_scene();
  PathTracerOptions ref_options = combined("dist+eq");
  ref_options.join_thinning = 0;
  const Image ref = ptt::render(sc, ref_options, 8192, 51).out;
  std::vector<std::pair<std::string, PathTracerOptions>> cases = {{"pool", combined("dist+eq+lt+join")},
                                                                  {"own subpaths", combined("dist+eq+lt+join")},
                                                                  {"pool, joins only", combined("dist+eq+join")},
                                                                  {"pool + light guide", combined("dist+eq+lt+join")}};
  cases[1].second.join_pool = false;
  cases[2].second.join_subpaths = 1;
  cases[3].second.guide_light = PathTracerOptions::Guiding::On;
  uint64_t seed = 52;
  for (const auto& [name, o] : cases) {
    const Image img = ptt::render(sc, o, 2048, seed++).out;
    for (const std::string ch : {"single", "multiple"}) ptt::check_agreement(ref, img, ch, name);
  }
}
