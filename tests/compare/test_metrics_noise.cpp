// rel_bias takes both inputs' noise out of the error: checked by hand, and by
// simulation with variances estimated from batches, as the methods do.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "batch_mean.h"
#include "compare/metrics.h"
#include "support/stats.h"

using namespace bs::cmp;

using test::sample_batch_mean;

TEST_CASE("metrics: rel_bias by hand", "[compare][metrics]") {
  MetricsSpec m;
  const std::vector<float> ref = {1, 2, 3, 4}, x = {1, 2, 3, 5}, x_var = {0, 0, 0.1f, 0.1f};
  const std::vector<float> ref_var = {0.01f, 0.04f, 0.09f, 0.16f};
  const Region r = make_region(OutputKind::Image, 2, 2, m);
  // sum d^2 = 1, sum var_ref = 0.3, sum var_x = 0.2, sum ref^2 = 30: (1 - 0.5) / (30 - 0.3)
  const Metrics e = compute_metrics(x, &x_var, ref, &ref_var, r, m);
  CHECK(e.rel_bias == Approx(std::sqrt(0.5 / 29.7)).epsilon(1e-6));
  CHECK(e.rel_bias == Approx(std::sqrt((e.rel_rms * e.rel_rms - e.noise_floor * e.noise_floor -
                                        e.method_noise * e.method_noise) / (1 - e.noise_floor * e.noise_floor)))
                          .epsilon(1e-6));  // the same from the row's own fields
  // se of the square: 4 sum max(0, d^2 - v) v + 2 sum v^2 = 4 (1 - 0.26) 0.26 + 2 (0.0001 + 0.0016 + 0.0361 + 0.0676)
  CHECK(e.rel_bias_se == Approx(std::sqrt(4 * 0.74 * 0.26 + 2 * 0.1054) / 29.7 / (2 * e.rel_bias)).epsilon(1e-5));
  CHECK(e.rel_bias_se < e.rel_rms_se * e.rel_rms / e.rel_bias);  // rel_rms_se counts the noise in d^2 as bias
  // More noise than error: the estimate is 0, its scale the se of the square.
  const std::vector<float> some_var = {0.5f, 0.5f, 0.5f, 0.5f};
  const Metrics z = compute_metrics(x, nullptr, ref, &some_var, r, m);
  CHECK(z.rel_bias == 0);
  CHECK(z.rel_bias_se > 0);
  // A reference that is all noise (sum var >= sum ref^2): nothing to measure against.
  const std::vector<float> big_var = {10, 10, 10, 10};
  CHECK(std::isnan(compute_metrics(x, nullptr, ref, &big_var, r, m).rel_bias));
}

TEST_CASE("metrics: rel_bias^2 is unbiased when both inputs carry batch noise", "[compare][metrics]") {
  // Truth t_i = 1 + i/n, bias b_i = 0.05 (method), noise sigma = 0.1 per batch
  // mean of 8 batches for both the reference and the method. Each trial
  // estimates sum b_i^2 = n b^2 by rel_bias^2 (sum ref^2 - sum var_ref), the
  // numerator of rel_bias; the naive rel_rms^2 sum ref^2 also counts the
  // noise, 2 n sigma^2 / 8 = 1.25 n b^2 more.
  const int n = 4000, batches = 8, trials = 200;
  const double b = 0.05, sigma = 0.1;
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> gauss(0.0, 1.0);
  MetricsSpec m;
  const Region region = make_region(OutputKind::Image, n, 1, m);
  std::vector<double> est(trials), naive(trials), bias(trials), bias_se(trials);
  std::vector<float> ref(n), ref_var(n), x(n), x_var(n);
  auto batch_mean = [&](double mean, float& out, float& var_of_mean) {
    sample_batch_mean(rng, gauss, mean, sigma, batches, out, var_of_mean);
  };
  for (int t = 0; t < trials; ++t) {
    double ref2 = 0;
    for (int i = 0; i < n; ++i) {
      const double truth = 1.0 + static_cast<double>(i) / n;
      batch_mean(truth, ref[i], ref_var[i]);
      batch_mean(truth + b, x[i], x_var[i]);
      ref2 += static_cast<double>(ref[i]) * ref[i];
    }
    const Metrics e = compute_metrics(x, &x_var, ref, &ref_var, region, m);
    REQUIRE(e.rel_bias > 0);  // far from the clip at 0 with these sizes
    double ref_var_sum = 0;
    for (float v : ref_var) ref_var_sum += v;
    est[t] = e.rel_bias * e.rel_bias * (ref2 - ref_var_sum);
    naive[t] = e.rel_rms * e.rel_rms * ref2;
    bias[t] = e.rel_bias;
    bias_se[t] = e.rel_bias_se;
  }
  auto mean_sd = [](const std::vector<double>& v) {
    double s = 0, s2 = 0;
    for (double a : v) s += a, s2 += a * a;
    const double mu = s / v.size();
    return std::pair{mu, std::sqrt((s2 - v.size() * mu * mu) / (v.size() - 1))};
  };
  const double expect = n * b * b;
  const auto [mu, sd] = mean_sd(est);
  const double z = (mu - expect) / (sd / std::sqrt(trials));
  INFO("mean " << mu << " expected " << expect << " sd " << sd << " z " << z);
  CHECK(std::abs(z) < bs::test::z_threshold(1e-3, 1));
  // The test has power: the uncorrected square is off by the noise, 2 n sigma^2 / batches.
  const auto [mu_naive, sd_naive] = mean_sd(naive);
  CHECK((mu_naive - expect) / (sd_naive / std::sqrt(trials)) > 20);
  // rel_bias_se describes the trial-to-trial spread of rel_bias, on the safe
  // side: its plug-ins max(0, d_i^2 - v_i) and v_i^2 are noisy per element
  // (v_i from 8 batches) and both lean high; measured here 1.13x. The sd of
  // 200 trials is itself known to about 5%.
  const auto [bmu, bsd] = mean_sd(bias);
  const auto [semu, sesd] = mean_sd(bias_se);
  INFO("sd of rel_bias " << bsd << " mean rel_bias_se " << semu);
  CHECK(semu > 0.9 * bsd);
  CHECK(semu < 1.3 * bsd);
  (void)bmu;
  (void)sesd;
}

TEST_CASE("metrics: rel_bias of a method half the truth is 0.5 however noisy the reference", "[compare][metrics]") {
  // x = truth / 2, deterministic: the true relative error is 0.5. With a
  // reference noise floor of about 0.4, sqrt(rel_rms^2 - noise_floor^2)
  // alone would say about 0.46 (its denominator counts the noise); rel_bias
  // frees both sums of it.
  const int n = 4000, batches = 8, trials = 50;
  const double sigma = 2.0;
  std::mt19937_64 rng(777);
  std::normal_distribution<double> gauss(0.0, 1.0);
  MetricsSpec m;
  const Region region = make_region(OutputKind::Image, n, 1, m);
  std::vector<float> ref(n), ref_var(n), x(n);
  double sum = 0, sum2 = 0, floor = 0, naive = 0;
  for (int t = 0; t < trials; ++t) {
    for (int i = 0; i < n; ++i) {
      const double truth = 1.0 + static_cast<double>(i) / n;
      x[i] = static_cast<float>(0.5 * truth);
      sample_batch_mean(rng, gauss, truth, sigma, batches, ref[i], ref_var[i]);
    }
    const Metrics e = compute_metrics(x, nullptr, ref, &ref_var, region, m);
    sum += e.rel_bias;
    sum2 += e.rel_bias * e.rel_bias;
    floor += e.noise_floor / trials;
    naive += std::sqrt(std::max(0.0, e.rel_rms * e.rel_rms - e.noise_floor * e.noise_floor)) / trials;
  }
  const double mu = sum / trials, sd = std::sqrt((sum2 - trials * mu * mu) / (trials - 1));
  INFO("mean rel_bias " << mu << " sd " << sd << " noise floor " << floor << " uncorrected " << naive);
  CHECK(floor > 0.35);
  CHECK(std::abs(mu - 0.5) < bs::test::z_threshold(1e-3, 1) * sd / std::sqrt(trials));
  CHECK(naive < 0.47);  // the test has power against the uncorrected denominator
}
