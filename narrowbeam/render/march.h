#pragma once
// Quadrature along a view ray: the midpoint rule with n nodes in a
// substituted variable u, t = t(u). f(t, w) receives each node and its weight
// w = (dt/du) du (length), so sum f * w approximates int f dt.
//  * uniform:     t = u (the paper's equal steps delta l),
//  * equiangular: t = delta + h tan u (removes the 1/|x - x_l|^2 of single
//                 scattering near the source; Kulla & Fajardo 2012),
//  * asinh:       t = t_c + a sinh u, density 1/sqrt(a^2 + (t - t_c)^2), which
//                 is proportional to 1 / r(t) for a ray passing the beam axis at
//                 distance a sin(gamma) at t_c: it cancels the 1/r of Psi,
// (The camera transmittance, t = -ln(T)/sigma with T uniform, was tried for
// the Psi term and is worse than equal steps: the in-scattering peaks where
// the ray passes the axis, far from where the transmittance is largest.)
#include <algorithm>
#include <cmath>

#include "core/util/quadrature.h"
#include "render/fast_math.h"

namespace bs::nb {

template <class F>
void march_uniform(double t0, double t1, int n, F&& f) {
  const double w = (t1 - t0) / n;
  for (int i = 0; i < n; ++i) f(t0 + (i + 0.5) * w, w);
}

template <class F>
void march_equiangular(double t0, double t1, double delta, double h, int n, F&& f) {
  const double a = std::atan2(t0 - delta, h), b = std::atan2(t1 - delta, h);
  const double du = (b - a) / n;
  for (int i = 0; i < n; ++i) {
    const double u = a + (i + 0.5) * du, c = std::cos(u);
    f(delta + h * std::tan(u), h / (c * c) * du);
  }
}

template <class F>
void march_asinh(double t0, double t1, double tc, double a, int n, F&& f) {
  const double u0 = std::asinh((t0 - tc) / a), u1 = std::asinh((t1 - tc) / a);
  const double du = (u1 - u0) / n;
  for (int i = 0; i < n; ++i) {
    const double u = u0 + (i + 0.5) * du;
    f(tc + a * std::sinh(u), a * std::cosh(u) * du);
  }
}

// Composite Gauss-Legendre: about n nodes as ceil(n / 8) equal panels of
// ceil(n / panels) nodes over [t0, t1] (smooth integrands converge far
// faster than with equal steps). The rule is looked up once per renderer
// (gauss_legendre() takes a lock), not once per ray.
struct GaussRule {
  int panels = 1, m = 1;              // panels, nodes per panel
  const double *x = nullptr, *w = nullptr;  // nodes and weights on [-1, 1]
};
inline GaussRule gauss_rule(int n) {
  n = std::max(n, 1);
  GaussRule r;
  r.panels = (n + 7) / 8;
  r.m = std::min((n + r.panels - 1) / r.panels, 64);
  bs::gauss_legendre(r.m, &r.x, &r.w);
  return r;
}

template <class F>
void march_gauss(const GaussRule& r, double t0, double t1, F&& f) {
  const double h = (t1 - t0) / r.panels;
  for (int p = 0; p < r.panels; ++p) {
    const double c = t0 + (p + 0.5) * h;
    for (int i = 0; i < r.m; ++i) f(c + 0.5 * h * r.x[i], 0.5 * h * r.w[i]);
  }
}

template <class F>
void march_gauss(double t0, double t1, int n, F&& f) {
  march_gauss(gauss_rule(n), t0, t1, f);
}

// Composite Gauss-Legendre in the asinh variable (see march_asinh). The
// nodes of a panel are c + delta_i with delta_i = h x_i / 2 symmetric about
// 0, so exp(u) = exp(c) exp(delta_i) needs one exp per panel and one per
// pair of nodes (exp(-delta) = 1 / exp(delta)) instead of one per node.
// The same from the ends u0 = asinh((t0 - tc) / a), u1 = asinh((t1 - tc) / a)
// computed by the caller (the vector march takes them from asinh_avx2).
template <class F>
void march_gauss_asinh_u(const GaussRule& r, double u0, double u1, double tc, double a, F&& f) {
  const double h = (u1 - u0) / r.panels;
  double e_node[64];  // exp(delta_i)
  for (int i = 0; i < (r.m + 1) / 2; ++i) {
    e_node[i] = fast_exp(0.5 * h * r.x[i]);
    e_node[r.m - 1 - i] = 1.0 / e_node[i];
  }
  if (r.m % 2) e_node[r.m / 2] = 1.0;  // the middle node, x = 0
  for (int p = 0; p < r.panels; ++p) {
    const double ec = fast_exp(u0 + (p + 0.5) * h), iec = 1.0 / ec;
    for (int i = 0; i < r.m; ++i) {
      const double e = ec * e_node[i], ie = iec * e_node[r.m - 1 - i];  // exp(u), exp(-u)
      f(tc + 0.5 * a * (e - ie), 0.5 * a * (e + ie) * (0.5 * h * r.w[i]));
    }
  }
}

template <class F>
void march_gauss_asinh(const GaussRule& r, double t0, double t1, double tc, double a, F&& f) {
  march_gauss_asinh_u(r, std::asinh((t0 - tc) / a), std::asinh((t1 - tc) / a), tc, a, f);
}

template <class F>
void march_gauss_asinh(double t0, double t1, double tc, double a, int n, F&& f) {
  march_gauss_asinh(gauss_rule(n), t0, t1, tc, a, f);
}

}  // namespace bs::nb
