#pragma once
// Deterministic 1-D quadrature used by the deterministic methods and as the
// independent reference in tests.
#include <functional>

namespace bs {

struct QuadResult {
  double value = 0;  // integral estimate
  double error = 0;  // estimated absolute error (|G7 - K15| summed over panels)
  int evaluations = 0;
};

// Adaptive Gauss-Kronrod (7, 15) on [a, b]: bisects the panel with the largest
// error until error <= max(abs_tol, rel_tol * |value|) or max_panels is hit.
QuadResult integrate(const std::function<double(double)>& f, double a, double b,
                     double rel_tol = 1e-10, double abs_tol = 0.0, int max_panels = 4000);

// Fixed n-point Gauss-Legendre rule on [-1, 1] (n <= 64), nodes/weights cached.
void gauss_legendre(int n, const double** nodes, const double** weights);

}  // namespace bs
