#pragma once
// Column density (int rho ds, length) along straight segments through a
// layered medium, for the innermost loop of psi_single.cpp's general path.
// Same profile and slab semantics as core/physics/density.h (rho depends on the layer
// coordinate h = dot(x, axis) only; vacuum outside [h_min, h_max]), and the
// same closed forms, but with no allocation per call: a segment of length len
// whose layer coordinate runs from ha to hb has column
//   len / |hb - ha| * int_{ha}^{hb} rho(h) dh     (or len * rho(ha) if parallel to the layers),
// and the h integral is summed piece by piece between the table knots it
// spans (exact on linear pieces, no global antiderivative, so no cancellation
// next to a 1e6 density jump).
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/physics/density.h"

namespace bs::nb {

class LayerColumn {
 public:
  explicit LayerColumn(const DensityProfile& d) : d_(d) {}

  double rho(double h) const { return d_.rho_at_h(h); }

  // int_a^b rho(h) dh for a <= b (length).
  double integral(double a, double b) const {
    a = std::max(a, d_.h_min);
    b = std::min(b, d_.h_max);
    if (!(b > a)) return 0.0;
    switch (d_.kind) {
      case DensityProfile::Kind::Constant:
        return d_.rho0 * (b - a);
      case DensityProfile::Kind::Exponential: {
        const double ra = d_.rho0 * std::exp(-(a - d_.h_ref) / d_.scale_height);
        if (!std::isfinite(b - a)) return ra * d_.scale_height;
        return ra * (b - a) * one_minus_exp_over((b - a) / d_.scale_height);
      }
      case DensityProfile::Kind::Table: {
        const std::vector<double>& kh = d_.knot_h;
        const std::vector<double>& kr = d_.knot_rho;
        const size_t k0 = static_cast<size_t>(std::upper_bound(kh.begin(), kh.end(), a) - kh.begin());
        double sum = 0, x = a, rx = table_rho(a);
        for (size_t k = k0; k < kh.size() && kh[k] < b; ++k) {
          sum += (kh[k] - x) * 0.5 * (rx + kr[k]);
          x = kh[k];
          rx = kr[k];
        }
        return sum + (b - x) * 0.5 * (rx + table_rho(b));
      }
    }
    return 0.0;
  }

  // Column of a segment of length len (>= 0) from layer coordinate ha to hb.
  double column(double ha, double hb, double len) const {
    const double dh = std::abs(hb - ha);
    if (!(dh > 1e-12 * len)) return len * rho(0.5 * (ha + hb));  // parallel to the layers
    return len / dh * integral(std::min(ha, hb), std::max(ha, hb));
  }

 private:
  // The table's value ignoring the slab (integral() clamps first).
  double table_rho(double h) const {
    const std::vector<double>& kh = d_.knot_h;
    const std::vector<double>& kr = d_.knot_rho;
    if (h <= kh.front()) return kr.front();
    if (h >= kh.back()) return kr.back();
    const size_t k = static_cast<size_t>(std::upper_bound(kh.begin(), kh.end(), h) - kh.begin());
    const double f = (h - kh[k - 1]) / (kh[k] - kh[k - 1]);
    return kr[k - 1] + f * (kr[k] - kr[k - 1]);
  }

  const DensityProfile& d_;
};

}  // namespace bs::nb
