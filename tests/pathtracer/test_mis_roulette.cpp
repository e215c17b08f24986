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

using G = PathTracerOptions::Guiding;

struct Case {
  std::string name, strategies;
  bool pool = true;
  int pool_size = 13, subpaths = 3, light_paths = 2;
  double thinning = 0.5;
  G light = G::Off;
};

PathTracerOptions options(const Case& c) {
  PathTracerOptions o;
  set_strategies(o, c.strategies);
  o.rr_depth = 1;  // the shares tested where the path sets differ most (test_agreement.cpp)
  o.join_pool = c.pool;
  o.join_pool_size = c.pool_size;
  o.join_subpaths = c.subpaths;
  o.light_paths = c.light_paths;
  o.join_thinning = c.thinning;
  o.guide_light = c.light;
  o.guide_camera = G::Off;
  o.guide_paths = 300;
  return o;
}

void agree(const Image& ref, const Image& img, const std::string& ch, const std::string& what) {
  const auto z = bs::test::z_test(ptt::chan(img, ch), ptt::se_of(img, ch), ptt::chan(ref, ch), ptt::se_of(ref, ch),
                                  1e-3, 1e-20);
  INFO(what << " [" << ch << "] per pixel: " << z.message);
  CHECK(z.pass);
  CHECK(z.tested > 40);
  const auto [a, sa] = ptt::image_sum(img, ch);
  const auto [b, sb] = ptt::image_sum(ref, ch);
  const auto zs = bs::test::z_test({a}, {sa}, {b}, {sb}, 1e-3);
  INFO(what << " [" << ch << "] image sum " << a << " +- " << sa << " vs " << b << " +- " << sb << ": " << zs.message);
  CHECK(zs.pass);
  CHECK(sa > 0);
}

}  // namespace

TEST_CASE("MIS under connection roulette and a small pool: all techniques equal camera paths alone",
          "[pathtracer][agreement]") {
  const Scene sc = ptt::mis_slab_scene();
  Case r{"camera paths alone", "dist+eq"};
  r.thinning = 0;
  const Image ref = ptt::render(sc, options(r), 8192, 51).out;
  Case own{"own subpaths", "dist+eq+lt+join"};
  own.pool = false;
  Case joins{"pool, joins only", "dist+eq+join"};
  joins.subpaths = 1;
  Case guided{"pool + light guide", "dist+eq+lt+join"};
  guided.light = G::On;
  uint64_t seed = 52;
  for (const Case& c : {Case{"pool", "dist+eq+lt+join"}, own, joins, guided}) {
    const Image img = ptt::render(sc, options(c), 2048, seed++).out;
    for (const std::string ch : {"single", "multiple"}) agree(ref, img, ch, c.name);
  }
}
