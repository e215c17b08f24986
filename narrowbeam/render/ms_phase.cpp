#include "render/ms_phase.h"

#include "core/util/quadrature.h"
#include "render/fast_math.h"

namespace bs::nb {
namespace {
// u / N(u) is tabulated on a uniform grid in s = u^(1/4): smooth in s over
// u in [0, 1], fine near u = 0 (s = 1e-3 is u = 1e-12), and no log per lookup.
constexpr int kTable = 1025;
constexpr double kUmin = 1e-12;
}  // namespace

MsPhase::MsPhase(MsReading reading, const PhaseFunction& p, double sigma_s) : reading_(reading), p_(p) {
  factor_ = reading == MsReading::Transport ? sigma_s * (1.0 - p.mean_cosine()) : sigma_s;
  table_.resize(kTable);
  for (int i = 0; i < kTable; ++i) {
    const double sq = static_cast<double>(i) / (kTable - 1);
    const double u = std::max(sq * sq * sq * sq, kUmin), su = std::sqrt(u);
    // Substitute theta = sqrt(u) phi so narrow kernels stay resolved.
    const double phi_max = kPi / su;
    const auto f = [&](double phi) { return kernel(phi) * std::sin(su * phi) / su; };
    double N = 0;
    const double edges[] = {0.0, 1.0, 3.0, 8.0, 20.0, phi_max};
    for (int k = 0; k + 1 < 6; ++k) {
      const double a = std::min(edges[k], phi_max), b = std::min(edges[k + 1], phi_max);
      if (b > a) N += integrate(f, a, b, 1e-10, 0.0, 400).value;
    }
    N *= 2.0 * kPi * u;
    table_[i] = u / N;
  }
}

double MsPhase::u_min() { return kUmin; }

double MsPhase::kernel(double phi) const {
  if (reading_ == MsReading::Transport) return std::exp(-0.5 * phi * phi);
  return p_.eval_theta(std::min(phi, kPi));
}

double MsPhase::inv_norm(double u, double inv_u) const {
  const double x = std::sqrt(std::sqrt(u)) * (kTable - 1);
  const int i = std::min(static_cast<int>(x), kTable - 2);
  const double f = x - i;
  return (table_[i] * (1 - f) + table_[i + 1] * f) * inv_u;
}

double MsPhase::eval(double theta, double l) const {
  const double u = std::clamp(-fast_expm1(-l), kUmin, 1.0);
  return kernel(theta / std::sqrt(u)) * inv_norm(u, 1.0 / u);
}

namespace {
// u = 1 - exp(-l) clamped to [kUmin, 1], and 1 / u. For 0 <= l <= 1/2 both
// come from fast_expm1's rational form with one division:
//   u = -2 R / (Q - R),  1 / u = -(Q - R) / (2 R),  R = -l P(l^2).
void one_minus_exp(double l, double* u, double* inv_u) {
  if (l >= 0 && l <= 0.5) {
    if (l < kUmin) {
      *u = kUmin;
      *inv_u = 1.0 / kUmin;
      return;
    }
    const double x = -l, xx = x * x;
    const double r = x * ((1.2617719307481059087798e-4 * xx + 3.0299440770744196129956e-2) * xx +
                          9.9999999999999999991025e-1);
    const double q = ((3.0019850513866445504159e-6 * xx + 2.5244834034968410419224e-3) * xx +
                      2.2726554820815502876593e-1) * xx + 2.0000000000000000000897e0;
    const double qr = q - r, dinv = 1.0 / (qr * r);
    *u = -2.0 * r * r * dinv;
    *inv_u = -0.5 * qr * qr * dinv;
    if (*u < kUmin) {
      *u = kUmin;
      *inv_u = 1.0 / kUmin;
    }
    return;
  }
  *u = std::clamp(1.0 - fast_exp(-l), kUmin, 1.0);
  *inv_u = 1.0 / *u;
}
}  // namespace

double MsPhase::eval_scaled(double theta, double l, double log_factor) const {
  double u, inv_u;
  one_minus_exp(l, &u, &inv_u);
  if (reading_ == MsReading::Transport) return fast_exp(log_factor - 0.5 * theta * theta * inv_u) * inv_norm(u, inv_u);
  return std::exp(log_factor) * kernel(theta / std::sqrt(u)) * inv_norm(u, inv_u);
}

}  // namespace bs::nb
