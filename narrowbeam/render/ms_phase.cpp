#include "render/ms_phase.h"

#include "core/quadrature.h"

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

double MsPhase::kernel(double phi) const {
  if (reading_ == MsReading::Transport) return std::exp(-0.5 * phi * phi);
  return p_.eval_theta(std::min(phi, kPi));
}

double MsPhase::inv_norm(double u) const {
  u = std::clamp(u, kUmin, 1.0);
  const double x = std::sqrt(std::sqrt(u)) * (kTable - 1);
  const int i = std::min(static_cast<int>(x), kTable - 2);
  const double f = x - i;
  return (table_[i] * (1 - f) + table_[i + 1] * f) / u;
}

double MsPhase::eval(double theta, double l) const {
  const double u = std::max(-std::expm1(-l), kUmin);
  return kernel(theta / std::sqrt(u)) * inv_norm(u);
}

}  // namespace bs::nb

namespace bs::nb {
double MsPhase::eval_scaled(double theta, double l, double log_factor) const {
  const double u = std::max(-std::expm1(-l), kUmin);
  if (reading_ == MsReading::Transport) return std::exp(log_factor - 0.5 * theta * theta / u) * inv_norm(u);
  return std::exp(log_factor) * kernel(theta / std::sqrt(u)) * inv_norm(u);
}
}  // namespace bs::nb
