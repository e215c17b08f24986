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

#include "core/quadrature.h"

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
// faster than with equal steps).
template <class F>
void march_gauss(double t0, double t1, int n, F&& f) {
  n = std::max(n, 1);
  const int panels = (n + 7) / 8, m = std::min((n + panels - 1) / panels, 64);
  const double *x, *w;
  bs::gauss_legendre(m, &x, &w);
  const double h = (t1 - t0) / panels;
  for (int p = 0; p < panels; ++p) {
    const double c = t0 + (p + 0.5) * h;
    for (int i = 0; i < m; ++i) f(c + 0.5 * h * x[i], 0.5 * h * w[i]);
  }
}

// Composite Gauss-Legendre in the asinh variable (see march_asinh).
template <class F>
void march_gauss_asinh(double t0, double t1, double tc, double a, int n, F&& f) {
  const double u0 = std::asinh((t0 - tc) / a), u1 = std::asinh((t1 - tc) / a);
  march_gauss(u0, u1, n, [&](double u, double w) {
    const double e = std::exp(u), ie = 1.0 / e;  // sinh and cosh from one exp
    f(tc + 0.5 * a * (e - ie), 0.5 * a * (e + ie) * w);
  });
}

}  // namespace bs::nb
