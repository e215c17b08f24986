// Resampled joins (join_resample.h): the draw against its own mixture P
// (chi-square over the candidates, scores over many orders of magnitude and
// zero ones, which P must still reach), and images made with them against
// camera paths alone (the one technique that needs no MIS with light
// subpaths; per pixel Sidak-corrected z-test and the image sum against its
// own standard error, fixed seeds), then bit-identical for 1 and 2 threads
// and through --resume.
#include <catch2/catch.hpp>

#include <cstdio>

#include "core/util/rng.h"
#include "pathtracer/join_resample.h"
#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;

namespace {

// p-value of n draws against n P(m); also checks that P sums to one and
// reaches every candidate.
double chi2_draws(const JoinResampler& r, int n, uint64_t seed) {
  std::vector<double> obs(r.size(), 0.0), expd(r.size(), 0.0);
  double total = 0;
  for (size_t m = 0; m < r.size(); ++m) {
    expd[m] = r.pmf(m);
    CHECK(expd[m] > 0);
    total += expd[m];
  }
  CHECK(total == Approx(1.0).epsilon(1e-12));
  Sampler s(seed, 3, 4);
  for (int i = 0; i < n; ++i) obs[r.sample(s.next())] += 1;
  for (double& e : expd) e *= n;
  return bs::test::chi2_pvalue(obs, expd);
}

PathTracerOptions options(const std::string& strategies, int candidates, int picks, int max_depth = 1024) {
  PathTracerOptions o;
  o.max_depth = max_depth;
  set_strategies(o, strategies);
  o.rr_depth = 1;  // as test_mis_roulette.cpp: where the path sets differ most
  o.join_pool_size = 13;
  o.light_paths = 2;
  o.join_candidates = candidates;
  o.join_subpaths = picks;
  o.guide_light = PathTracerOptions::Guiding::Off;
  o.guide_camera = PathTracerOptions::Guiding::Off;
  return o;
}

}  // namespace

TEST_CASE("resampled joins: draws follow the mixture, which sums to one", "[pathtracer][sampler]") {
  JoinResampler r;
  // Scores from 1e-30 to 1e3 with zeros between: the uniform part of P
  // must still draw the zero and the tiny ones at eps / N.
  const double w[] = {1e-30, 0.0, 5.0, 1e3, 0.0, 2.5e-3, 40.0, 1.0, 1e-8, 300.0, 0.0, 7.0};
  int q = 0;
  for (const double x : w) r.add(q / 4, q % 4 + 1, x), ++q;
  const double p = chi2_draws(r, 200000, 1);
  INFO("p = " << p);
  CHECK(p > 1e-4);
  CHECK(r.pmf(1) == Approx(JoinResampler::kEps / 12));
  // All scores zero: uniform.
  JoinResampler z;
  for (int m = 0; m < 7; ++m) z.add(0, m + 1, 0.0);
  const double pz = chi2_draws(z, 70000, 2);
  INFO("all zero: p = " << pz);
  CHECK(pz > 1e-4);
  CHECK(z.pmf(3) == Approx(1.0 / 7));
  // One candidate.
  JoinResampler one;
  one.add(0, 1, 2.0);
  CHECK(one.sample(0.999999) == 0);
  CHECK(one.pmf(0) == Approx(1.0));
}

TEST_CASE("resampled joins agree with camera paths alone", "[pathtracer][agreement]") {
  const Scene sc = ptt::mis_slab_scene();
  PathTracerOptions ref_o = options("dist+eq", 0, 2);
  ref_o.join_thinning = 0;
  const Image ref = ptt::render(sc, ref_o, 8192, 51).out;
  uint64_t seed = 61;
  // Few candidates and picks with light tracing; many with the joins alone.
  // (A weight that forgets the candidate count fails; one whose P has eps 0.2
  // against the draw's 0.1, 4% high on the joins here, is within the noise.)
  for (const auto& [st, cand, picks, spp] : {std::tuple{"dist+eq+lt+join", 4, 2, 1024}, std::tuple{"dist+eq+join", 16, 1, 2048}}) {
    const Image img = ptt::render(sc, options(st, cand, picks), spp, seed++).out;
    for (const std::string ch : {"single", "multiple"}) {
      const auto z = bs::test::z_test(ptt::chan(img, ch), ptt::se_of(img, ch), ptt::chan(ref, ch), ptt::se_of(ref, ch),
                                      1e-3, 1e-20);
      INFO(st << ", " << cand << " candidates, " << picks << " picks [" << ch << "] per pixel: " << z.message);
      CHECK(z.pass);
      CHECK(z.tested > 40);
      const auto [a, sa] = ptt::image_sum(img, ch);
      const auto [b, sb] = ptt::image_sum(ref, ch);
      const auto zs = bs::test::z_test({a}, {sa}, {b}, {sb}, 1e-3);
      INFO("image sum " << a << " +- " << sa << " vs " << b << " +- " << sb << ": " << zs.message);
      CHECK(zs.pass);
      CHECK(sa > 0);
    }
  }
}

TEST_CASE("resampled joins: bit-identical for 1 and 2 threads and through resume", "[pathtracer][determinism]") {
  const Scene sc = ptt::mis_slab_scene();
  const PathTracerOptions o = options("dist+eq+lt+join", 8, 2);
  const Image a = ptt::render(sc, o, 24, 5, 1).out;
  const Image b = ptt::render(sc, o, 24, 5, 2).out;
  CHECK(ptt::chan(a, "total") == ptt::chan(b, "total"));
  const Image half = ptt::render(sc, o, 12, 5, 2).out;
  const Image resumed = ptt::render(sc, o, 24, 5, 2, &half).out;
  CHECK(ptt::chan(resumed, "total") == ptt::chan(a, "total"));
  CHECK(ptt::chan(resumed, "total.var") == ptt::chan(a, "total.var"));
  // And the resampled joins changed the image (they were on).
  const Image off = ptt::render(sc, options("dist+eq+lt+join", 0, 2), 24, 5, 2).out;
  CHECK(ptt::chan(off, "total") != ptt::chan(a, "total"));
}
