// error_lo / error_hi, the 95% interval of the headline error: its coverage
// held by simulation (a noisy reference, a noisy method, both; errors from 0
// to well above the noise), the all-zero candidate, and `resolved`.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "batch_mean.h"
#include "compare/metrics.h"

using namespace bs::cmp;

namespace {

// A fresh distribution per element, so that no cached draw carries over.
void batch_mean(std::mt19937_64& rng, double mean, double sigma, int batches, float& out, float& var) {
  std::normal_distribution<double> g(0.0, 1.0);
  test::sample_batch_mean(rng, g, mean, sigma, batches, out, var);
}

struct Scenario {
  const char* name;
  double error;      // true ||bias|| / ||truth||
  double ref_noise;  // per-batch sigma of the reference, in units of the mean truth (0 = exact)
  double x_noise;    // the same for the method (0 = deterministic)
};

struct Coverage {
  double fieller = 0, naive = 0;  // fraction of trials whose interval holds the true error
};

// A shaft-like truth (a bright band over a dim floor, 1:50), a bias of
// another shape (strongest off the band) scaled to the target error, and
// noise whose sigma grows like sqrt(truth), the way photon noise does.
Coverage simulate(const Scenario& sc, int trials, uint64_t seed) {
  const int n = 400, batches = 16;
  std::vector<double> truth(n), shape(n);
  double t2 = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = (i + 0.5) / n;
    truth[i] = 0.02 + std::exp(-std::pow((u - 0.5) / 0.1, 2));
    shape[i] = std::sin(7 * u) * (0.3 + std::abs(u - 0.5));
    t2 += truth[i] * truth[i];
    s2 += shape[i] * shape[i];
  }
  const double scale = sc.error * std::sqrt(t2 / s2);
  double mean_truth = 0;
  for (double t : truth) mean_truth += t / n;
  MetricsSpec m;
  const Region region = make_region(OutputKind::Image, n, 1, m);
  std::mt19937_64 rng(seed);
  std::vector<float> ref(n), ref_var(n), x(n), x_var(n);
  int hit = 0, hit_naive = 0;
  const VarianceDof dof{sc.x_noise > 0 ? batches - 1.0 : 0.0, sc.ref_noise > 0 ? batches - 1.0 : 0.0};
  for (int t = 0; t < trials; ++t) {
    for (int i = 0; i < n; ++i) {
      const double sig = std::sqrt(truth[i] / mean_truth) * mean_truth;
      const double xm = truth[i] + scale * shape[i];
      if (sc.ref_noise > 0) batch_mean(rng, truth[i], sc.ref_noise * sig, batches, ref[i], ref_var[i]);
      else ref[i] = static_cast<float>(truth[i]), ref_var[i] = 0;
      if (sc.x_noise > 0) batch_mean(rng, xm, sc.x_noise * sig, batches, x[i], x_var[i]);
      else x[i] = static_cast<float>(xm), x_var[i] = 0;
    }
    const Metrics e = compute_metrics(x, sc.x_noise > 0 ? &x_var : nullptr, ref, sc.ref_noise > 0 ? &ref_var : nullptr,
                                      region, m, dof);
    if (e.error_lo <= sc.error && sc.error <= e.error_hi) ++hit;
    const double lo = e.rel_bias - 1.96 * e.rel_bias_se, hi = e.rel_bias + 1.96 * e.rel_bias_se;
    if (lo <= sc.error && sc.error <= hi) ++hit_naive;
  }
  return {static_cast<double>(hit) / trials, static_cast<double>(hit_naive) / trials};
}

}  // namespace

TEST_CASE("metrics: Fieller's interval by hand", "[compare][metrics]") {
  // No noise at all: the interval is the point S / T.
  auto [lo, hi] = fieller_interval(0.25, 1.0, 0, 0, 0);
  CHECK(lo == Approx(0.25));
  CHECK(hi == Approx(0.25));
  // Only S noisy (sd 0.01), T exact: S / T +- 1.96 x 0.01.
  std::tie(lo, hi) = fieller_interval(0.25, 1.0, 1e-4, 0, 0);
  CHECK(lo == Approx(0.25 - 0.0196).epsilon(1e-3));
  CHECK(hi == Approx(0.25 + 0.0196).epsilon(1e-3));
  // S within its noise of 0: the interval starts at 0.
  std::tie(lo, hi) = fieller_interval(0.005, 1.0, 1e-4, 0, 0);
  CHECK(lo == 0);
  CHECK(hi == Approx(0.005 + 0.0196).epsilon(1e-3));
  // T not clearly positive (sd 1 for T = 1): no upper bound.
  std::tie(lo, hi) = fieller_interval(0.25, 1.0, 1e-4, 0, 1.0);
  CHECK(std::isinf(hi));
}

TEST_CASE("metrics: the error's 95% interval covers the truth 95% of the time", "[compare][metrics]") {
  // 1000 trials per scenario: the binomial sd of a 95% coverage is 0.7%, so
  // +-3% (the contract) is more than 4 sd of slack for the simulation itself.
  // ref_noise 3 gives a noise floor of about 0.2, 6 about 0.4 (the old default sweep's).
  const Scenario cases[] = {
      {"noisy reference, error 0.3", 0.3, 3, 0},   {"noisy reference, error 0.05", 0.05, 3, 0},
      {"noisy reference, error 0", 0.0, 3, 0},     {"very noisy reference, error 0.4", 0.4, 6, 0},
      {"noisy method, error 0.3", 0.3, 0, 3},      {"noisy method, error 0.05", 0.05, 0, 3},
      {"noisy method, error 0", 0.0, 0, 3},        {"both noisy, error 0.3", 0.3, 3, 3},
      {"both noisy, error 0.05", 0.05, 3, 3},      {"both noisy, error 0.7", 0.7, 6, 6},
  };
  double worst_naive = 0;
  uint64_t seed = 2026;
  for (const auto& sc : cases) {
    const Coverage c = simulate(sc, 1000, seed++);
    INFO(sc.name << ": coverage " << c.fieller << " (error +- 1.96 rel_bias_se: " << c.naive << ")");
    // At a true error of 0 the interval is clipped at 0: it holds 0 whenever
    // S is not 1.96 sd above 0, one-sided, so 97.5% is its honest coverage.
    const double target = sc.error == 0 ? 0.975 : 0.95;
    CHECK(std::abs(c.fieller - target) <= 0.03);
    CHECK(c.fieller <= 0.99);
    worst_naive = std::max(worst_naive, std::abs(c.naive - target));
  }
  // The test has power: the symmetric interval from rel_bias_se (whose
  // plug-ins are clipped, and which ignores the skew near 0) is off by more
  // than the tolerance somewhere.
  INFO("worst coverage error of error +- 1.96 rel_bias_se: " << worst_naive);
  CHECK(worst_naive > 0.03);
}

TEST_CASE("metrics: an all-zero candidate scores error >= 0.9 and resolved, however noisy the reference",
          "[compare][metrics]") {
  const int n = 2000, batches = 8;
  MetricsSpec m;
  const Region region = make_region(OutputKind::Image, n, 1, m);
  std::mt19937_64 rng(99);
  std::vector<float> ref(n), ref_var(n), zero(n, 0.0f);
  for (double sigma : {0.5, 2.0, 4.0, 6.0}) {  // noise floors of about 0.06 to 0.7
    for (int i = 0; i < n; ++i) batch_mean(rng, 1.0 + std::sin(0.01 * i), sigma, batches, ref[i], ref_var[i]);
    const Metrics e = compute_metrics(zero, nullptr, ref, &ref_var, region, m, {0, batches - 1.0});
    INFO("noise floor " << e.noise_floor << ": error " << e.error << " [" << e.error_lo << ", " << e.error_hi << "]");
    CHECK(e.error == Approx(1.0));
    CHECK(e.error_lo >= 0.9);
    CHECK(e.resolved);
    CHECK(e.noise_floor > 0.04);
  }
}

TEST_CASE("metrics: resolved needs a narrow interval, absolute or relative", "[compare][metrics]") {
  MetricsSpec m;  // resolve_width 0.05, resolve_fraction 0.1
  const int n = 1000;
  const Region region = make_region(OutputKind::Image, n, 1, m);
  std::vector<float> ref(n, 1.0f), x(n, 1.8f), small(n, 1e-6f), large(n, 0.5f);
  const Metrics sharp = compute_metrics(x, nullptr, ref, &small, region, m);
  CHECK(sharp.error == Approx(0.8).epsilon(1e-4));
  CHECK(sharp.resolved);
  // var 0.5 per element (noise floor 0.7): error 0.53, the interval wide.
  const Metrics wide = compute_metrics(x, nullptr, ref, &large, region, m);
  INFO("wide: [" << wide.error_lo << ", " << wide.error_hi << "]");
  CHECK(wide.error_hi - wide.error_lo > 0.1);
  CHECK_FALSE(wide.resolved);
  m.resolve_width = 1.0;  // a lax user
  CHECK(compute_metrics(x, nullptr, ref, &large, region, m).resolved);
  // Non-finite output: no error, never resolved.
  x[3] = std::nanf("");
  const Metrics bad = compute_metrics(x, nullptr, ref, &small, region, m);
  CHECK(std::isnan(bad.error));
  CHECK_FALSE(bad.resolved);
}
