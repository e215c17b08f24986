// The heuristic distribution function (Eqs. 25, 27 and 55, corrected in docs/paper-notes.md).
#include <cmath>

#include "heuristic.h"

#include "core/util/math.h"
#include "core/util/quadrature.h"

namespace bs::nb {

namespace {
constexpr double kInvSqrt2 = 0.70710678118654752440;
constexpr double kInvSqrt2Pi = 0.39894228040143267794;
double phi(double x) { return kInvSqrt2Pi * std::exp(-0.5 * x * x); }  // standard normal pdf

// int_{x0}^{x1} G, 0 <= x0 <= x1. G is smooth on the scale 1 / max(1, x);
// the antiderivative H(x) = x G(x) - phi(x) is used only where it cannot cancel.
double integral_G(double x0, double x1) {
  x1 = std::min(x1, 40.0);  // G(40) < 1e-300
  if (!(x1 > x0)) return 0.0;
  const int panels = static_cast<int>(std::ceil((x1 - x0) * std::max(1.0, x0) / 0.5));
  if (panels > 4 && x0 < 3.0) {
    auto H = [](double x) { return x * G(x) - phi(x); };
    return H(x1) - H(x0);
  }
  const double *xs, *ws;
  gauss_legendre(10, &xs, &ws);
  const int p = std::min(panels, 400);
  const double w = (x1 - x0) / p;
  double sum = 0;
  for (int k = 0; k < p; ++k) {
    const double c = x0 + (k + 0.5) * w;
    for (int q = 0; q < 10; ++q) sum += ws[q] * G(c + 0.5 * w * xs[q]);
  }
  return 0.5 * w * sum;
}
}  // namespace

double G(double x) { return 0.5 * std::erfc(x * kInvSqrt2); }

double log_G(double x) {
  if (x < 35.0) return std::log(G(x));
  // Asymptotic series of erfc for y = x / sqrt 2 >= 24.7 (relative error < 1e-10).
  const double y = x * kInvSqrt2, y2 = y * y;
  return -y2 - std::log(y * std::sqrt(kPi)) + std::log1p(-0.5 / y2 + 0.75 / (y2 * y2) - 1.875 / (y2 * y2 * y2)) -
         std::log(2.0);
}

double psi_heuristic(double alpha, double beta, double r) {
  if (!(alpha > 0) || !(beta > 0)) return 0.0;
  if (!(r > 0)) return kInf;  // the 1/|r| singularity on the axis (integrable)
  return alpha / r * G(r / beta);
}

double psi_heuristic_annulus(double alpha, double beta, double r0, double r1) {
  if (!(alpha > 0) || !(beta > 0)) return 0.0;
  r0 = std::max(0.0, r0);
  if (!(r1 > r0)) return psi_heuristic(alpha, beta, r0);
  // (1 / (pi (r1^2 - r0^2))) int 2 pi r alpha / r G(r / beta) dr: the 1/r cancels
  // against the area element, so the axis bin is integrated exactly.
  const double area = (r1 - r0) * (r1 + r0);
  return 2.0 * alpha * beta * integral_G(r0 / beta, r1 / beta) / area;
}

double r_threshold(double alpha, double beta, double psi_th) { return r_threshold_from(alpha, beta, psi_th, 0.0); }

double r_threshold_from(double alpha, double beta, double psi_th, double x_guess) {
  if (!(alpha > 0) || !(beta > 0)) return 0.0;
  if (!(psi_th > 0)) return kInf;
  // Solve log G(x) - log x = log c, c = psi_th beta / alpha, x = r / beta, in
  // y = log x: g(y) falls with slope <= -1, so safeguarded Newton converges
  // fast (2-3 steps from the previous axis sample's root).
  const double logc = std::log(psi_th) + std::log(beta) - std::log(alpha);
  auto g = [&](double y) { return log_G(std::exp(y)) - y - logc; };
  const double y_min = -700, y_max = std::log(60.0);
  double lo = y_min, hi = y_max;
  double y = x_guess > 0 ? std::clamp(std::log(x_guess), y_min, y_max)
                         : std::clamp(-logc - std::log(2.0), y_min, y_max);  // G ~ 1/2 for small x
  for (int it = 0; it < 200; ++it) {
    const double gy = g(y);
    if (std::abs(gy) < 1e-13) break;  // log Psi(r) - log psi_th: Psi(r_th) = psi_th to 1e-13 relative
    if (gy > 0) lo = y; else hi = y;
    if (gy <= 0 && y <= y_min) return std::exp(y_min) * beta;  // Psi < psi_th already at r = e^-700 beta
    if (gy >= 0 && y >= y_max) return std::exp(y_max) * beta;  // psi_th below what G can resolve
    const double x = std::exp(y);
    const double dg = -x * std::exp(std::log(kInvSqrt2Pi) - 0.5 * x * x - log_G(x)) - 1.0;  // -x phi/G - 1
    double yn = y - gy / dg;
    if (!(yn > lo && yn < hi)) yn = 0.5 * (lo + hi);
    const bool done = std::abs(yn - y) < 1e-13 * std::max(1.0, std::abs(y)) || hi - lo < 1e-13;
    y = yn;
    if (done) break;
  }
  return std::exp(y) * beta;
}

}  // namespace bs::nb
