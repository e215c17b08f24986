#include "metrics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace bs::cmp {

Region make_region(const std::string& kind, int width, int height, const MetricsSpec& m) {
  Region r;
  r.mask.assign(static_cast<size_t>(width) * height, 1);
  if (kind == "psi" && m.psi_axis_bins > 0) {
    for (int i = 0; i < height; ++i)
      for (int j = 0; j < std::min(m.psi_axis_bins, width); ++j) r.mask[static_cast<size_t>(i) * width + j] = 0;
    r.description = m.psi_axis_bins == 1 ? "psi bins r >= dr (axis spike excluded)"
                                         : fmt::format("psi bins r >= {} dr (axis spike excluded)", m.psi_axis_bins);
  } else {
    r.description = kind == "psi" ? "all psi bins" : "all pixels";
  }
  return r;
}

double percentile(std::vector<double>& v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

Metrics compute_metrics(const std::vector<float>& x, const std::vector<float>* x_var, const std::vector<float>& ref,
                        const std::vector<float>* ref_var, const Region& region, const MetricsSpec& m) {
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
    if (!std::isfinite(v)) {
      ++out.non_finite;
      continue;
    }
    err2 += (v - r) * (v - r);
    d2v += (v - r) * (v - r) * (vr + vx);
    b2v += std::max(0.0, (v - r) * (v - r) - vr - vx) * (vr + vx);  // bias_i^2 estimated without the noise
    const double denom = std::max(std::abs(r), eps_floor);
    rel.push_back(denom > 0 ? std::abs(v - r) / denom : (v == r ? 0.0 : std::numeric_limits<double>::infinity()));
  }
  const double norm = std::sqrt(ref2);
  out.noise_floor = norm > 0 ? std::sqrt(rvar) / norm : kNaN;
  out.method_noise = norm > 0 ? std::sqrt(xvar) / norm : kNaN;
  if (out.non_finite > 0 || !(norm > 0)) {
    out.rel_rms = out.max_rel = out.p95_rel = out.rel_rms_se = out.rel_bias = out.rel_bias_se = kNaN;
    out.above_noise = true;
    return out;
  }
  out.rel_rms = std::sqrt(err2) / norm;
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
  out.max_rel = rel.empty() ? 0.0 : *std::max_element(rel.begin(), rel.end());
  out.p95_rel = percentile(rel, 0.95);
  out.above_noise = out.rel_rms > m.above_noise_factor * out.noise_floor;
  return out;
}

nlohmann::json metrics_json(const Metrics& m, bool method_has_var) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"rel_rms", num(m.rel_rms)},
          {"rel_rms_se", num(m.rel_rms_se)},
          {"rel_bias", num(m.rel_bias)},
          {"rel_bias_se", num(m.rel_bias_se)},
          {"max_rel", num(m.max_rel)},
          {"p95_rel", num(m.p95_rel)},
          {"noise_floor", num(m.noise_floor)},
          {"above_noise", m.above_noise},
          {"method_noise", method_has_var ? num(m.method_noise) : nlohmann::json(nullptr)},
          {"elements", m.elements}};
}

}  // namespace bs::cmp
