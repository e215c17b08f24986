#include "step_moments.h"

#include <cmath>

namespace bs::nb::detail {

namespace {
double factorial(int k) {
  double f = 1;
  for (int i = 2; i <= k; ++i) f *= i;
  return f;
}

// The alternating series of L_k and J_k: first, then the terms
// t_n = t_{n-1} (-x) / (n + k + 1) for n = n0, n0 + 1, ... until one falls
// below 1e-18 of the sum.
double alternating_series(double first, int n0, int k, double x) {
  double term = first, sum = first;
  for (int n = n0; n < 60; ++n) {
    term *= -x / (n + k + 1);
    sum += term;
    if (std::abs(term) < 1e-18 * std::abs(sum)) break;
  }
  return sum;
}

// L_k by its Taylor series in x (alternating, fast for x < 1):
// L_k = sum_n (-x)^n / n! * n! k! / (n + k + 1)! = sum_n (-x)^n k! / (n + k + 1)!
double series_L(int k, double x) { return alternating_series(factorial(k) / factorial(k + 1), 1, k, x); }
}  // namespace

double one_minus_exp(double x) { return -std::expm1(-x); }

double L(int k, double x) {
  if (x < 1.0) return series_L(k, x);
  // I_k = int_0^1 t^k e^{-xt} dt by upward recurrence (stable for x >= 1, k <= 2).
  const double e = std::exp(-x);
  const double I0 = one_minus_exp(x) / x;
  const double I1 = (I0 - e) / x;
  const double I2 = (2 * I1 - e) / x;
  if (k == 0) return I0;
  if (k == 1) return I0 - I1;
  return I0 - 2 * I1 + I2;
}

double J(int k, double x) {
  if (x >= 1.0) return 1.0 / (k + 1) - L(k, x);
  // J_k = sum_{n>=1} (-1)^{n+1} x^n k! / (n + k + 1)!: the n = 0 term of L_k
  // is 1/(k+1) and cancels analytically, so no digits are lost as x -> 0.
  return alternating_series(x * factorial(k) / factorial(k + 2), 2, k, x);  // from n = 1
}

StepMoments step_moments(double x) {
  const double l0 = L(0, x);
  return {L(1, x) / l0, L(2, x) / l0};
}

}  // namespace bs::nb::detail
