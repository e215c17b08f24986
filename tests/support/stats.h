#pragma once
// Statistical acceptance tests shared by every Monte Carlo test. A test fails
// only when the data are improbable under the null hypothesis "the estimator
// is right", at a significance corrected for the number of comparisons.
#include <cstddef>
#include <string>
#include <vector>

namespace bs::test {

// Two-sided z threshold for significance alpha shared among n comparisons
// (Sidak: per-comparison alpha_1 = 1 - (1 - alpha)^(1/n)).
double z_threshold(double alpha, size_t n);

struct ZTestResult {
  bool pass = true;
  double worst_z = 0;     // largest |z| seen
  size_t worst_index = 0;
  double threshold = 0;
  size_t tested = 0;      // comparisons with a usable standard error
  std::string message;    // human-readable summary for failures
};

// Per-element z-test of estimates x (standard errors se_x) against expected
// values e (standard errors se_e, may be empty for exact references).
// Elements whose combined se is 0 must match exactly (within abs_exact).
ZTestResult z_test(const std::vector<double>& x, const std::vector<double>& se_x, const std::vector<double>& e,
                   const std::vector<double>& se_e = {}, double alpha = 1e-3, double abs_exact = 0.0);

// Pearson chi-square goodness of fit of observed counts against expected
// counts (both per cell); cells with expected < min_expected are pooled
// (pbrt's Chi2Test). Returns the p-value; degrees of freedom = pooled cells - 1.
double chi2_pvalue(const std::vector<double>& observed, const std::vector<double>& expected,
                   double min_expected = 5.0, int* dof_out = nullptr);

// Regularised upper incomplete gamma Q(a, x).
double gamma_q(double a, double x);

}  // namespace bs::test
