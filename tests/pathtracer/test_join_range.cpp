// The joins' distance roulette (join_thinning.h g(t), options.h join_range):
// a join is kept with probability q and weighed 1/q. Unbiased only if the
// weight is the inverse of the probability that decided. Tests: (1) for a
// grid of cosines and distances, in the homogeneous (exp) and the bounded
// (1/t^2 only) form, the roulette's weight integrated over its uniform u is
// 1 (exactly: it is a step in u, whose edge q is found by bisection; a weight
// that were not 1/q, or a q that were not the decision's, would not be), and
// q is never above the phase-only q; (2) images: the whole-path
// MIS scene with joins only beside camera paths (dist+eq+join) under a strong
// phase and distance roulette (eps 0.5, range 0.5 mean free paths: most
// joins kept with q << 1) against camera paths alone (dist+eq, no roulette),
// per pixel (Sidak-corrected z-test) and on the image sum, fixed seeds.
#include <catch2/catch.hpp>

#include <cstdio>

#include "core/physics/phase.h"
#include "pathtracer/join_thinning.h"
#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;

TEST_CASE("join distance roulette: the weight integrates to one over u", "[pathtracer]") {
  const auto ph = make_gaussian_phase(0.1);
  for (double sigma : {0.0, 1.3}) {
    JoinThinning th(*ph, 0.5);
    th.set_range(0.4, sigma);
    REQUIRE(th.range_on());
    int thinned = 0;
    for (float c1 : {1.0f, 0.9f, 0.5f, -0.2f})
      for (float c2 : {1.0f, 0.95f, 0.3f})
        for (float t : {0.1f, 0.4f, 0.6f, 1.5f, 4.0f}) {
          // The roulette is a step in u: kept (weight w) for u < q, dropped
          // above. q by bisection, then E_u[weight] = q w exactly.
          auto kept_at = [&](double u) { return th.roulette(c1, c2, t, t * t, u) > 0; };
          auto phase_kept_at = [&](double u) { return th.roulette(c1, c2, u) > 0; };
          auto edge = [](auto&& kept) {
            if (!kept(0.0)) return 0.0;
            double lo = 0, hi = 1;
            for (int k = 0; k < 200 && hi - lo > 0; ++k) {
              const double mid = 0.5 * (lo + hi);
              if (mid == lo || mid == hi) break;
              (kept(mid) ? lo : hi) = mid;
            }
            return hi;
          };
          const double q = edge(kept_at), q_phase = edge(phase_kept_at);
          const double w = th.roulette(c1, c2, t, t * t, 0.0);
          INFO("sigma " << sigma << " c1 " << c1 << " c2 " << c2 << " t " << t << ": q " << q << ", weight " << w
                        << ", phase-only q " << q_phase);
          REQUIRE(q > 0);
          CHECK(q <= q_phase);
          if (q < q_phase) ++thinned;
          // The same weight everywhere it is kept, and nothing kept above q.
          for (double f : {0.25, 0.5, 0.999}) CHECK(th.roulette(c1, c2, t, t * t, f * q) == w);
          if (q < 1) CHECK(!kept_at(std::min(1.0, q * 1.001 + 1e-300)));
          CHECK(std::abs(q * w - 1) <= 1e-12);
        }
    CHECK(thinned > 10);  // the distance factor acted on most of the grid
  }
}

TEST_CASE("join distance roulette: images agree with camera paths alone", "[pathtracer][agreement]") {
  const Scene sc = ptt::mis_slab_scene();
  PathTracerOptions alone = ptt::agreement_options("dist+eq"), joined = ptt::agreement_options("dist+eq+join");
  alone.join_thinning = alone.join_range = 0;
  joined.join_thinning = joined.join_range = 0.5;
  const Image ref = ptt::render(sc, alone, 8192, 71).out;
  const Image img = ptt::render(sc, joined, 4096, 72).out;
  CHECK(img.meta.count("pt.join_range") == 1);
  CHECK(ref.meta.count("pt.join_range") == 0);  // off: pt-4's options
  for (const std::string ch : {"single", "multiple"}) ptt::check_agreement(ref, img, ch, "join range 0.5");
  joined.join_range = -1;
  CHECK_THROWS(ptt::render(sc, joined, 1));
}
