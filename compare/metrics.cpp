#include "metrics.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace bs::cmp {

Region make_region(OutputKind kind, int width, int height, const MetricsSpec& m, double dr) {
  Region r;
  r.mask.assign(static_cast<size_t>(width) * height, 1);
  if (kind != OutputKind::Psi) {
    r.description = "all pixels";
    return r;
  }
  int j_min = 0;  // r bins j < j_min are left out
  if (m.psi_axis_bins >= 0) {
    j_min = std::min(m.psi_axis_bins, width);
    r.description = j_min == 0   ? "all psi bins"
                    : j_min == 1 ? "psi bins r >= dr (axis spike excluded)"
                                 : fmt::format("psi bins r >= {} dr (axis spike excluded)", j_min);
  } else if (m.psi_axis_radius > 0 && !(dr > 0)) {
    // Every beamshaft tool records its grid; a hand-made file may not.
    j_min = std::min(1, width);
    r.description = "psi bins r >= dr (axis spike excluded; the output records no grid for psi_axis_radius)";
  } else if (m.psi_axis_radius > 0) {
    // The first bin whose inner edge j dr is at or past the radius (a bin
    // that straddles it is left out, so the region never reaches inside).
    j_min = static_cast<int>(std::min<double>(width, std::ceil(m.psi_axis_radius / dr * (1 - 1e-12))));
    r.description = fmt::format("psi bins r >= {:.6g} (axis spike excluded: psi_axis_radius {:.6g})", j_min * dr,
                                m.psi_axis_radius);
  } else {
    r.description = "all psi bins";
  }
  for (int i = 0; i < height; ++i)
    for (int j = 0; j < j_min; ++j) r.mask[static_cast<size_t>(i) * width + j] = 0;
  return r;
}

double psi_dr_of(const Image& out) {
  const auto it = out.meta.find("scene");
  if (it == out.meta.end()) return 0;
  const nlohmann::json j = nlohmann::json::parse(it->second, nullptr, false);
  if (!j.is_object() || !j.contains("psi") || !j["psi"].is_object()) return 0;
  const nlohmann::json& g = j["psi"];
  if (!g.contains("r_max") || !g["r_max"].is_number() || !g.contains("nr") || !g["nr"].is_number()) return 0;
  const double r_max = g["r_max"].get<double>(), nr = g["nr"].get<double>();
  return r_max > 0 && nr >= 1 && std::isfinite(r_max) ? r_max / nr : 0;
}

double percentile(std::vector<double>& v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::pair<double, double> fieller_interval(double S, double T, double v_s, double c, double v_t, double z) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double z2 = z * z;
  // rho^2 a - 2 rho b + k <= 0
  const double a = T * T - z2 * v_t, b = S * T - z2 * c, k = S * S - z2 * v_s;
  if (!(T > 0) || !(a > 0)) return {0.0, kInf};  // T not clearly above 0: no upper bound
  const double disc = b * b - a * k;
  double lo, hi;
  if (disc >= 0) {
    const double sq = std::sqrt(disc);
    lo = (b - sq) / a;
    hi = (b + sq) / a;
  } else {  // plug-in variances not jointly positive: the delta method at rho = S / T
    const double rho = S / T;
    const double half = z * std::sqrt(std::max(0.0, v_s - 2 * rho * c + rho * rho * v_t)) / T;
    lo = rho - half;
    hi = rho + half;
  }
  return {std::max(0.0, lo), std::max(0.0, hi)};
}

double sidak_z(double alpha, size_t n) {
  const double a1 = 1 - std::pow(1 - alpha, 1.0 / static_cast<double>(std::max<size_t>(n, 1)));
  double lo = 0, hi = 40;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > a1 ? lo : hi) = mid;
  }
  return hi;
}

double variance_dof_of(const Image& out) {
  const auto it = out.meta.find("variance_dof");
  if (it == out.meta.end()) return 0;
  try {
    const double d = std::stod(it->second);
    return std::isfinite(d) && d > 0 ? d : 0;
  } catch (const std::exception&) {
    return 0;
  }
}

double reference_noise_floor(OutputKind kind, int width, int height, const std::vector<float>& value,
                             const std::vector<float>* var, const MetricsSpec& m, double dr) {
  if (!var) return std::numeric_limits<double>::infinity();
  return compute_metrics(value, nullptr, value, var, make_region(kind, width, height, m, dr), m).noise_floor;
}

Metrics compute_metrics(const std::vector<float>& x, const std::vector<float>* x_var, const std::vector<float>& ref,
                        const std::vector<float>* ref_var, const Region& region, const MetricsSpec& m,
                        VarianceDof dof) {
  const size_t n = ref.size();
  if (x.size() != n || region.mask.size() != n || (x_var && x_var->size() != n) || (ref_var && ref_var->size() != n))
    throw std::invalid_argument("compute_metrics: sizes differ");
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Metrics out;
  double ref_max = 0;
  for (size_t i = 0; i < n; ++i)
    if (region.mask[i]) ref_max = std::max(ref_max, std::abs(static_cast<double>(ref[i])));
  const double eps_floor = m.floor_fraction * ref_max;
  out.eps_floor = eps_floor;
  double err2 = 0, ref2 = 0, rvar = 0, xvar = 0, d2v = 0, b2v = 0, v2 = 0;
  // Fieller's interval (header): unbiased sums for Var(S), Var(T), Cov(S, T)
  // (unclipped per element, so that pure-noise elements add nothing on
  // average) and the variance estimates' own noise.
  double s_dv = 0, s_tv = 0, s_btv = 0, vr2 = 0, vx2 = 0, vrvx = 0;
  double mse = 0, mse_bias = 0;  // sums of the per-element relative squared error
  std::vector<double> rel;
  for (size_t i = 0; i < n; ++i) {
    if (!region.mask[i]) continue;
    ++out.elements;
    const double r = ref[i], v = x[i];
    ref2 += r * r;
    const double vr = ref_var ? std::max(0.0, static_cast<double>((*ref_var)[i])) : 0.0;
    const double vx = x_var ? std::max(0.0, static_cast<double>((*x_var)[i])) : 0.0;
    rvar += vr;
    xvar += vx;
    v2 += (vr + vx) * (vr + vx);
    vr2 += vr * vr;
    vx2 += vx * vx;
    vrvx += vr * vx;
    s_tv += (r * r - vr) * vr;
    if (!std::isfinite(v)) {
      ++out.non_finite;
      continue;
    }
    err2 += (v - r) * (v - r);
    d2v += (v - r) * (v - r) * (vr + vx);
    b2v += std::max(0.0, (v - r) * (v - r) - vr - vx) * (vr + vx);  // bias_i^2 estimated without the noise
    s_dv += ((v - r) * (v - r) - vr - vx) * (vr + vx);
    s_btv += ((v - r) * r + vr) * vr;
    const double rden = r * r + eps_floor * eps_floor;
    if (rden > 0) {
      mse += (v - r) * (v - r) / rden;
      mse_bias += ((v - r) * (v - r) - vr - vx) / rden;
    }
    const double denom = std::max(std::abs(r), eps_floor);
    rel.push_back(denom > 0 ? std::abs(v - r) / denom : (v == r ? 0.0 : std::numeric_limits<double>::infinity()));
  }
  const double norm = std::sqrt(ref2);
  out.noise_floor = norm > 0 ? std::sqrt(rvar) / norm : kNaN;
  out.method_noise = norm > 0 ? std::sqrt(xvar) / norm : kNaN;
  if (out.non_finite > 0 || !(norm > 0)) {
    out.rel_rms = out.max_rel = out.p95_rel = out.rel_rms_se = out.rel_bias = out.rel_bias_se = kNaN;
    out.rel_mse = out.rel_mse_bias = kNaN;
    out.error = out.error_lo = out.error_hi = kNaN;
    out.above_noise = true;
    out.resolved = false;
    return out;
  }
  out.rel_rms = std::sqrt(err2) / norm;
  out.rel_mse = mse / static_cast<double>(out.elements);
  out.rel_mse_bias = mse_bias / static_cast<double>(out.elements);
  const double se2 = std::sqrt(4 * d2v + 2 * v2) / ref2;
  out.rel_rms_se = out.rel_rms > 0 ? se2 / (2 * out.rel_rms) : std::sqrt(se2);
  // Both sums freed of the noise: E[sum ref^2] = sum truth^2 + sum var_ref.
  const double truth2 = ref2 - rvar;
  if (truth2 > 0) {
    out.rel_bias = std::sqrt(std::max(0.0, err2 - rvar - xvar) / truth2);
    const double se2_bias = std::sqrt(4 * b2v + 2 * v2) / truth2;
    out.rel_bias_se = out.rel_bias > 0 ? se2_bias / (2 * out.rel_bias) : std::sqrt(se2_bias);
  } else {  // the reference is all noise: nothing to measure against
    out.rel_bias = out.rel_bias_se = kNaN;
  }
  {
    const double S = err2 - rvar - xvar, T = truth2;
    // A variance from dof degrees of freedom has E[var_hat^2] = var^2 (1 + 2 / dof):
    // k = 2 / (dof + 2) turns sums of var_hat^2 into the unbiased corrections.
    const double kr = dof.ref > 0 ? 2 / (dof.ref + 2) : 0.0, kx = dof.x > 0 ? 2 / (dof.x + 2) : 0.0;
    const double sum_v2 = vr2 * (1 - kr) + 2 * vrvx + vx2 * (1 - kx);  // sum v_i^2
    const double sum_vr2 = vr2 * (1 - kr);                             // sum var_ref_i^2
    // Not clipped at 0: a clipped estimate leans high where the error is
    // small, and the interval would over-cover (tests/compare/test_metrics_interval.cpp).
    const double bias2v = s_dv + kr * vr2 + kx * vx2;                  // sum bias_i^2 v_i
    const double t2v = s_tv + kr * vr2;                                // sum truth_i^2 var_ref_i
    const double btv = s_btv - kr * vr2;                               // sum bias_i truth_i var_ref_i
    const double nr = kr * vr2, nx = kx * vx2;                         // Var of the sums of var estimates
    // Each variance at least its pure-noise part's half, should the bias
    // terms' own noise pull it below that.
    const double v_s = std::max(4 * bias2v + 2 * sum_v2 + nr + nx, sum_v2);
    const double v_t = std::max(4 * t2v + 2 * sum_vr2 + nr, sum_vr2);
    const double c = 2 * sum_vr2 - 4 * btv + nr;
    const auto [lo, hi] = fieller_interval(S, T, v_s, c, v_t);
    out.error = truth2 > 0 ? out.rel_bias : kNaN;
    out.error_lo = std::sqrt(lo);
    out.error_hi = std::sqrt(hi);
    out.resolved = std::isfinite(out.error) && std::isfinite(out.error_hi) &&
                   out.error_hi - out.error_lo <= 2 * std::max(m.resolve_width, m.resolve_fraction * out.error);
  }
  out.max_rel = rel.empty() ? 0.0 : *std::max_element(rel.begin(), rel.end());
  out.p95_rel = percentile(rel, 0.95);
  out.above_noise = out.rel_rms > m.above_noise_factor * out.noise_floor;
  return out;
}

nlohmann::json metrics_json(const Metrics& m, bool method_has_var) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"error", num(m.error)},
          {"error_lo", num(m.error_lo)},
          {"error_hi", num(m.error_hi)},
          {"resolved", m.resolved},
          {"rel_rms", num(m.rel_rms)},
          {"rel_rms_se", num(m.rel_rms_se)},
          {"rel_bias", num(m.rel_bias)},
          {"rel_bias_se", num(m.rel_bias_se)},
          {"rel_mse", num(m.rel_mse)},
          {"rel_mse_bias", num(m.rel_mse_bias)},
          {"flip", num(m.flip)},
          {"max_rel", num(m.max_rel)},
          {"p95_rel", num(m.p95_rel)},
          {"noise_floor", num(m.noise_floor)},
          {"above_noise", m.above_noise},
          {"method_noise", method_has_var ? num(m.method_noise) : nlohmann::json(nullptr)},
          {"elements", m.elements}};
}

std::optional<FlipResult> image_flip_map(const std::vector<float>& x, const std::vector<float>& ref, int width,
                                         int height) {
  if (x.size() != ref.size() || x.size() != static_cast<size_t>(width) * static_cast<size_t>(height))
    throw std::invalid_argument("image_flip: sizes differ");
  // flip_hdr refuses these with an InputError; a row reports them as null instead.
  for (size_t i = 0; i < x.size(); ++i)
    if (!(std::isfinite(x[i]) && x[i] >= 0 && std::isfinite(ref[i]) && ref[i] >= 0)) return std::nullopt;
  if (std::none_of(ref.begin(), ref.end(), [](float v) { return v > 0; })) return std::nullopt;  // nothing to expose
  return flip_hdr(ref.data(), x.data(), width, height, 1);
}

double image_flip(const std::vector<float>& x, const std::vector<float>& ref, int width, int height) {
  const auto f = image_flip_map(x, ref, width, height);
  return f ? f->mean : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace bs::cmp
