#include "core/util/quadrature.h"

#include <cmath>
#include <map>
#include <mutex>
#include <queue>
#include <vector>

#include "core/util/gauss_kronrod.h"

namespace bs {
namespace {

using gauss_kronrod::kXk;
using gauss_kronrod::kWk;
using gauss_kronrod::kWg;

struct Panel {
  double a, b, value, error;
  bool operator<(const Panel& o) const { return error < o.error; }
};

Panel gk15(const std::function<double(double)>& f, double a, double b) {
  const double c = 0.5 * (a + b), h = 0.5 * (b - a);
  const double fc = f(c);
  double rk = fc * kWk[7], rg = fc * kWg[3];
  for (int j = 0; j < 7; ++j) {
    const double dx = h * kXk[j];
    const double fs = f(c - dx) + f(c + dx);
    rk += kWk[j] * fs;
    if (j % 2 == 1) rg += kWg[j / 2] * fs;
  }
  return {a, b, rk * h, std::abs((rk - rg) * h)};
}

}  // namespace

QuadResult integrate(const std::function<double(double)>& f, double a, double b, double rel_tol,
                     double abs_tol, int max_panels) {
  QuadResult r;
  if (a == b) return r;
  std::priority_queue<Panel> heap;
  heap.push(gk15(f, a, b));
  double value = heap.top().value, error = heap.top().error;
  int panels = 1;
  while (error > std::max(abs_tol, rel_tol * std::abs(value)) && panels < max_panels) {
    const Panel p = heap.top();
    heap.pop();
    const double m = 0.5 * (p.a + p.b);
    if (!(m > p.a && m < p.b)) {  // cannot split further in floating point
      heap.push({p.a, p.b, p.value, 0.0});
      error -= p.error;
      continue;
    }
    const Panel l = gk15(f, p.a, m), rr = gk15(f, m, p.b);
    value += l.value + rr.value - p.value;
    error += l.error + rr.error - p.error;
    heap.push(l);
    heap.push(rr);
    ++panels;
  }
  // Re-sum for accuracy (the running sums drift by rounding).
  value = 0;
  error = 0;
  while (!heap.empty()) {
    value += heap.top().value;
    error += heap.top().error;
    heap.pop();
  }
  r.value = value;
  r.error = error;
  r.evaluations = 15 * (2 * panels - 1);
  return r;
}

void gauss_legendre(int n, const double** nodes, const double** weights) {
  static std::mutex mu;
  static std::map<int, std::pair<std::vector<double>, std::vector<double>>> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(n);
  if (it == cache.end()) {
    std::vector<double> x(n), w(n);
    for (int i = 0; i < n; ++i) {  // Newton on P_n from the Chebyshev guess
      double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), pp = 0;
      for (int iter = 0; iter < 100; ++iter) {
        double p1 = 1, p2 = 0;
        for (int j = 1; j <= n; ++j) {
          const double p3 = p2;
          p2 = p1;
          p1 = ((2.0 * j - 1) * z * p2 - (j - 1.0) * p3) / j;
        }
        pp = n * (z * p1 - p2) / (z * z - 1);
        const double dz = p1 / pp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x[i] = z;
      w[i] = 2.0 / ((1 - z * z) * pp * pp);
    }
    it = cache.emplace(n, std::make_pair(std::move(x), std::move(w))).first;
  }
  *nodes = it->second.first.data();
  *weights = it->second.second.data();
}

}  // namespace bs
