#include "stats.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numeric>

namespace bs::test {

namespace {
// Inverse of the standard normal upper tail by bisection on erfc (slow, exact enough).
double upper_tail_inverse(double p) {
  double lo = 0, hi = 40;
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (lo + hi);
    if (0.5 * std::erfc(m / std::sqrt(2.0)) > p) lo = m;
    else hi = m;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

double z_threshold(double alpha, size_t n) {
  const double a1 = -std::expm1(std::log1p(-alpha) / static_cast<double>(std::max<size_t>(n, 1)));
  return upper_tail_inverse(0.5 * a1);
}

ZTestResult z_test(const std::vector<double>& x, const std::vector<double>& se_x, const std::vector<double>& e,
                   const std::vector<double>& se_e, double alpha, double abs_exact) {
  ZTestResult r;
  size_t n = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double s2 = se_x[i] * se_x[i] + (se_e.empty() ? 0.0 : se_e[i] * se_e[i]);
    if (s2 > 0) ++n;
  }
  r.tested = n;
  r.threshold = z_threshold(alpha, n);
  for (size_t i = 0; i < x.size(); ++i) {
    const double s2 = se_x[i] * se_x[i] + (se_e.empty() ? 0.0 : se_e[i] * se_e[i]);
    const double d = x[i] - e[i];
    if (!std::isfinite(x[i])) {
      r.pass = false;
      r.message = fmt::format("element {} is not finite ({})", i, x[i]);
      r.worst_index = i;
      return r;
    }
    if (s2 <= 0) {
      if (std::abs(d) > abs_exact) {
        r.pass = false;
        r.worst_index = i;
        r.message = fmt::format("element {}: {} vs exact {} with zero standard error", i, x[i], e[i]);
        return r;
      }
      continue;
    }
    const double z = d / std::sqrt(s2);
    if (std::abs(z) > std::abs(r.worst_z)) {
      r.worst_z = z;
      r.worst_index = i;
    }
  }
  r.pass = r.pass && std::abs(r.worst_z) <= r.threshold;
  const size_t w = r.worst_index;
  if (!x.empty())
    r.message = fmt::format("{} comparisons, worst z = {:.3f} at element {} (estimate {:.6g}, expected {:.6g}), "
                            "threshold {:.3f}",
                            n, r.worst_z, w, x[w], e[w], r.threshold);
  return r;
}

double gamma_q(double a, double x) {
  if (x <= 0) return 1.0;
  const double gln = std::lgamma(a);
  if (x < a + 1) {  // series for P
    double ap = a, sum = 1.0 / a, del = sum;
    for (int n = 0; n < 10000; ++n) {
      ap += 1;
      del *= x / ap;
      sum += del;
      if (std::abs(del) < std::abs(sum) * 1e-15) break;
    }
    return 1.0 - sum * std::exp(-x + a * std::log(x) - gln);
  }
  // Continued fraction for Q (Lentz).
  double b = x + 1 - a, c = 1e300, d = 1 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1) < 1e-15) break;
  }
  return std::exp(-x + a * std::log(x) - gln) * h;
}

double chi2_pvalue(const std::vector<double>& observed, const std::vector<double>& expected, double min_expected,
                   int* dof_out) {
  // Pool cells in order of increasing expectation until each pool reaches min_expected.
  std::vector<size_t> order(expected.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return expected[a] < expected[b]; });
  double chsq = 0, pool_o = 0, pool_e = 0;
  int cells = 0;
  for (size_t k : order) {
    if (expected[k] < min_expected) {
      pool_o += observed[k];
      pool_e += expected[k];
      if (pool_e >= min_expected) {
        chsq += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        ++cells;
        pool_o = pool_e = 0;
      }
      continue;
    }
    if (expected[k] == 0) {
      if (observed[k] > 0) return 0.0;
      continue;
    }
    chsq += (observed[k] - expected[k]) * (observed[k] - expected[k]) / expected[k];
    ++cells;
  }
  if (pool_e > 0) {
    chsq += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
    ++cells;
  } else if (pool_o > 0) {
    return 0.0;
  }
  const int dof = cells - 1;
  if (dof_out) *dof_out = dof;
  if (dof <= 0) return 1.0;
  return gamma_q(0.5 * dof, 0.5 * chsq);
}

}  // namespace bs::test
