#pragma once
// Globally adaptive Gauss-Kronrod (7, 15) over a list of breakpoints, for the
// nested quadratures of psi_single.cpp. Unlike core/util/quadrature.h's integrate()
// it starts from several panels (so kinks and jumps at known points are panel
// edges, never inside a panel), takes the integrand as a template (no
// std::function call in the innermost loop) and needs no heap allocation for
// up to kMaxPanels panels. The error budget is global: the panel with the
// largest error estimate is bisected until the sum is <= max(abs_tol, rel_tol |I|).
#include <algorithm>
#include <array>
#include <cmath>

#include "core/util/gauss_kronrod.h"

namespace bs::nb {

struct GkResult {
  double value = 0;  // integral estimate
  double error = 0;  // sum of the panels' error estimates (QUADPACK's, see gk15)
  int evaluations = 0;
};

namespace gk_detail {
using gauss_kronrod::kXk;
using gauss_kronrod::kWk;
using gauss_kronrod::kWg;
struct Panel { double a, b, value, error; };

// One GK15 panel. The error is QUADPACK's (qk15): |K15 - G7| scaled as
// resasc * min(1, (200 |K15 - G7| / resasc)^1.5), resasc = int |f - mean|,
// which tracks the K15 error of smooth integrands instead of the far larger
// G7 error; floored at 50 eps int |f| (rounding).
template <class F>
Panel gk15(F& f, double a, double b) {
  const double c = 0.5 * (a + b), h = 0.5 * (b - a);
  double fv[15];
  fv[7] = f(c);
  for (int j = 0; j < 7; ++j) {
    const double dx = h * kXk[j];
    fv[j] = f(c - dx);
    fv[14 - j] = f(c + dx);
  }
  double rk = fv[7] * kWk[7], rg = fv[7] * kWg[3], rabs = std::abs(fv[7]) * kWk[7];
  for (int j = 0; j < 7; ++j) {
    const double fs = fv[j] + fv[14 - j];
    rk += kWk[j] * fs;
    rabs += kWk[j] * (std::abs(fv[j]) + std::abs(fv[14 - j]));
    if (j % 2 == 1) rg += kWg[j / 2] * fs;
  }
  const double mean = 0.5 * rk;
  double rasc = kWk[7] * std::abs(fv[7] - mean);
  for (int j = 0; j < 7; ++j) rasc += kWk[j] * (std::abs(fv[j] - mean) + std::abs(fv[14 - j] - mean));
  double err = std::abs((rk - rg) * h);
  rasc *= std::abs(h);
  if (rasc != 0 && err != 0) {
    const double q = 200 * err / rasc;
    err = rasc * std::min(1.0, q * std::sqrt(q));  // q^1.5
  }
  err = std::max(err, 50 * 2.220446049250313e-16 * rabs * std::abs(h));
  return {a, b, rk * h, err};
}
}  // namespace gk_detail

constexpr int kMaxPanels = 256;

// cuts: increasing breakpoints cuts[0] < ... < cuts[n-1] (n >= 2; equal
// neighbours are skipped). max_panels <= kMaxPanels.
template <class F>
GkResult integrate_gk(F&& f, const double* cuts, int n, double rel_tol, double abs_tol, int max_panels = 64) {
  using gk_detail::Panel;
  std::array<Panel, kMaxPanels> p;
  max_panels = std::min(max_panels, kMaxPanels);
  int np = 0;
  GkResult r;
  double value = 0, error = 0;
  for (int k = 0; k + 1 < n && np < max_panels; ++k) {
    if (!(cuts[k + 1] > cuts[k])) continue;
    p[np] = gk_detail::gk15(f, cuts[k], cuts[k + 1]);
    value += p[np].value;
    error += p[np].error;
    ++np;
  }
  r.evaluations = 15 * np;
  while (np > 0 && error > std::max(abs_tol, rel_tol * std::abs(value)) && np < max_panels) {
    int worst = 0;
    for (int k = 1; k < np; ++k)
      if (p[k].error > p[worst].error) worst = k;
    const Panel w = p[worst];
    const double m = 0.5 * (w.a + w.b);
    if (!(m > w.a && m < w.b) || w.error == 0) break;  // cannot split further in floating point
    p[worst] = gk_detail::gk15(f, w.a, m);
    p[np] = gk_detail::gk15(f, m, w.b);
    value += p[worst].value + p[np].value - w.value;
    error += p[worst].error + p[np].error - w.error;
    ++np;
    r.evaluations += 30;
  }
  // Re-sum: the running sums drift by rounding.
  value = error = 0;
  for (int k = 0; k < np; ++k) {
    value += p[k].value;
    error += p[k].error;
  }
  r.value = value;
  r.error = error;
  return r;
}

}  // namespace bs::nb
