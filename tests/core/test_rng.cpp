// The counter-based random stream: a pure function of its key, uniform on
// [0, 1), and different keys give unrelated streams.
#include <catch2/catch.hpp>

#include "core/util/rng.h"
#include "support/stats.h"

using bs::Sampler;

TEST_CASE("Sampler streams are pure functions of (seed, a, b)", "[rng]") {
  Sampler a(42, 7, 3), b(42, 7, 3);
  for (int i = 0; i < 1000; ++i) REQUIRE(a.next_u32() == b.next_u32());
  // Neighbouring keys differ from the first draw on.
  int same = 0;
  for (uint64_t k = 0; k < 1000; ++k) {
    Sampler x(42, k, 0), y(42, k + 1, 0), z(42, k, 1), w(43, k, 0);
    const uint32_t v = x.next_u32();
    same += (v == y.next_u32()) + (v == z.next_u32()) + (v == w.next_u32());
  }
  CHECK(same == 0);
}

TEST_CASE("Sampler::next is uniform on the unit interval (chi-square, lag-1 pairs)", "[rng][stat]") {
  const int bins = 1000, pair_bins = 32;
  std::vector<double> obs(bins, 0.0), pairs(pair_bins * pair_bins, 0.0);
  double lo = 1, hi = 0;
  const size_t n = 1000000;
  for (size_t k = 0; k < n / 100; ++k) {
    Sampler s(9, k);
    double prev = s.next();
    for (int i = 0; i < 100; ++i) {
      const double u = i == 0 ? prev : s.next();
      lo = std::min(lo, u);
      hi = std::max(hi, u);
      obs[static_cast<size_t>(u * bins)] += 1;
      if (i > 0) pairs[static_cast<size_t>(prev * pair_bins) * pair_bins + static_cast<size_t>(u * pair_bins)] += 1;
      prev = u;
    }
  }
  CHECK(lo >= 0.0);
  CHECK(hi < 1.0);
  const double p1 = bs::test::chi2_pvalue(obs, std::vector<double>(bins, static_cast<double>(n) / bins));
  const double np = static_cast<double>(n / 100 * 99);
  const double p2 = bs::test::chi2_pvalue(pairs, std::vector<double>(pairs.size(), np / pairs.size()));
  INFO("uniformity p = " << p1 << ", pairs p = " << p2);
  CHECK(p1 > 5e-4);
  CHECK(p2 > 5e-4);
}
