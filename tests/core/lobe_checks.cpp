#include "lobe_checks.h"

#include <algorithm>
#include <cmath>

#include "core/util/quadrature.h"
#include "support/stats.h"

namespace bs::test {

std::vector<double> lobe_breakpoints(double scale) {
  std::vector<double> b = {0.0, kPi};
  for (int k = -12; k <= 12; ++k) {
    const double x = scale * std::ldexp(1.0, k);
    if (x > 0 && x < kPi) {
      b.push_back(x);
      b.push_back(kPi - x);
    }
  }
  std::sort(b.begin(), b.end());
  b.erase(std::unique(b.begin(), b.end()), b.end());
  return b;
}

double sphere_integral(const std::function<double(double)>& p, const std::function<double(double)>& f, double a,
                       double b, double scale) {
  const auto bp = lobe_breakpoints(scale);
  auto g = [&](double t) { return 2.0 * kPi * std::sin(t) * p(t) * f(t); };
  double sum = 0;
  double lo = a;
  for (double x : bp) {
    if (x <= lo) continue;
    const double hi = std::min(x, b);
    sum += integrate(g, lo, hi, 1e-13, 1e-300, 20000).value;
    lo = hi;
    if (lo >= b) break;
  }
  return sum;
}

std::vector<double> equal_probability_edges(const std::function<double(double)>& p, double scale, int K) {
  const double total = sphere_integral(p, scale);
  std::vector<double> e = {0.0};
  double prev = 0, prev_cdf = 0;
  for (int k = 1; k < K; ++k) {
    const double target = total * k / K;
    double lo = prev, hi = kPi;
    for (int it = 0; it < 60; ++it) {
      const double m = 0.5 * (lo + hi);
      const double c = prev_cdf + sphere_integral(p, [](double) { return 1.0; }, prev, m, scale);
      (c < target ? lo : hi) = m;
    }
    const double edge = 0.5 * (lo + hi);
    if (edge > prev) {
      prev_cdf += sphere_integral(p, [](double) { return 1.0; }, prev, edge, scale);
      prev = edge;
      e.push_back(edge);
    }
  }
  e.push_back(kPi);
  return e;
}

DirectionStats direction_stats(const std::function<double(double)>& p, double scale, const Vec3& axis,
                               const std::function<Vec3(Sampler&)>& draw, size_t n, uint64_t seed, int n_theta,
                               int n_phi) {
  const std::vector<double> edges = equal_probability_edges(p, scale, n_theta);
  const int nt = static_cast<int>(edges.size()) - 1;
  std::vector<double> expected(static_cast<size_t>(nt) * n_phi), observed(expected.size(), 0.0);
  const double total = sphere_integral(p, scale);
  for (int i = 0; i < nt; ++i) {
    const double pi = sphere_integral(p, [](double) { return 1.0; }, edges[i], edges[i + 1], scale) / total;
    for (int j = 0; j < n_phi; ++j) expected[static_cast<size_t>(i) * n_phi + j] = pi * n / n_phi;
  }
  // Own frame: Gram-Schmidt against the coordinate axis least aligned with `axis`.
  const Vec3 w = normalize(axis);
  const Vec3 helper = std::abs(w.x) < 0.5 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  const Vec3 e1 = normalize(helper - w * dot(helper, w));
  const Vec3 e2 = cross(w, e1);
  double s1 = 0, s1q = 0, s2 = 0, s2q = 0;
  for (size_t k = 0; k < n; ++k) {
    Sampler s(seed, k);
    const Vec3 d = draw(s);
    const double theta = angle_between(w, d);
    const double phi = std::atan2(dot(d, e2), dot(d, e1));
    int i = static_cast<int>(std::upper_bound(edges.begin(), edges.end(), theta) - edges.begin()) - 1;
    i = std::clamp(i, 0, nt - 1);
    int j = static_cast<int>(std::floor((phi + kPi) / (2 * kPi) * n_phi));
    j = std::clamp(j, 0, n_phi - 1);
    observed[static_cast<size_t>(i) * n_phi + j] += 1;
    const double sh = std::sin(0.5 * theta);
    const double omc = 2 * sh * sh;  // 1 - cos(theta) without cancellation
    s1 += omc;
    s1q += omc * omc;
    s2 += theta * theta;
    s2q += theta * theta * theta * theta;
  }
  DirectionStats r;
  r.chi2_p = chi2_pvalue(observed, expected, 5.0, &r.dof);
  const double dn = static_cast<double>(n);
  r.mean_1mcos = s1 / dn;
  r.se_1mcos = std::sqrt(std::max(0.0, s1q / dn - r.mean_1mcos * r.mean_1mcos) / (dn - 1));
  r.mean_t2 = s2 / dn;
  r.se_t2 = std::sqrt(std::max(0.0, s2q / dn - r.mean_t2 * r.mean_t2) / (dn - 1));
  return r;
}

double sidak_alpha(double alpha, size_t count) {
  return -std::expm1(std::log1p(-alpha) / static_cast<double>(std::max<size_t>(count, 1)));
}

}  // namespace bs::test
