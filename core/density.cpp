#include "density.h"

#include <algorithm>

namespace bs {

double DensityProfile::rho_at_h(double h) const {
  if (h < h_min || h > h_max) return 0.0;
  switch (kind) {
    case Kind::Constant:
      return rho0;
    case Kind::Exponential:
      return rho0 * std::exp(-(h - h_ref) / scale_height);
    case Kind::Table: {
      if (h <= knot_h.front()) return knot_rho.front();
      if (h >= knot_h.back()) return knot_rho.back();
      const auto it = std::upper_bound(knot_h.begin(), knot_h.end(), h);
      const size_t k = static_cast<size_t>(it - knot_h.begin());
      const double f = (h - knot_h[k - 1]) / (knot_h[k] - knot_h[k - 1]);
      return knot_rho[k - 1] + f * (knot_rho[k] - knot_rho[k - 1]);
    }
  }
  return 0.0;
}

template <class F>
void DensityProfile::for_each_piece(double h0, double mu, double dt, F&& f) const {
  // Ray parameter interval inside the slab.
  double ta = 0, tb = dt;
  if (bounded()) {
    if (std::abs(mu) < 1e-300) {
      if (h0 < h_min || h0 > h_max) return;
    } else {
      double t1 = (h_min - h0) / mu, t2 = (h_max - h0) / mu;
      if (t1 > t2) std::swap(t1, t2);
      ta = std::max(ta, t1);
      tb = std::min(tb, t2);
    }
  }
  if (!(tb > ta)) return;
  auto rho_t = [&](double t) {
    const double h = std::isfinite(t) ? h0 + mu * t : (mu > 0 ? kInf : (mu < 0 ? -kInf : h0));
    return rho_at_h(std::clamp(h, h_min, h_max));
  };
  if (kind != Kind::Table || std::abs(mu) < 1e-300) {
    f(ta, tb, rho_t(ta), rho_t(tb));
    return;
  }
  // Knot crossings in t, in increasing order.
  std::vector<double> cuts;
  for (double hk : knot_h) {
    const double t = (hk - h0) / mu;
    if (t > ta && t < tb) cuts.push_back(t);
  }
  std::sort(cuts.begin(), cuts.end());
  double prev = ta;
  for (double c : cuts) {
    if (f(prev, c, rho_t(prev), rho_t(c))) return;
    prev = c;
  }
  // Past the last knot crossing a table is constant; on an unbounded piece pass
  // its exact tail value (rho_t(prev) is a rounding away from the last knot,
  // which would turn a zero tail into a tiny positive density).
  f(prev, tb, std::isfinite(tb) ? rho_t(prev) : rho_t(tb), rho_t(tb));
}

double DensityProfile::column(double h0, double mu, double dt) const {
  double sum = 0;
  for_each_piece(h0, mu, dt, [&](double ta, double tb, double ra, double rb) {
    const double len = tb - ta;
    if (!std::isfinite(len)) {
      // An unbounded last piece (dt = inf): rho * inf would be NaN for rho = 0,
      // and the exponential converges to rho(ta) H / mu when it decays.
      if (kind == Kind::Exponential && mu > 0) sum += ra * scale_height / mu;
      else if (ra > 0 || rb > 0) sum = kInf;
      return false;
    }
    if (kind == Kind::Exponential) {
      // rho(ta) * int_0^len exp(-mu s / H) ds, written to stay exact as mu -> 0.
      sum += ra * len * one_minus_exp_over(mu * len / scale_height);
    } else {
      sum += 0.5 * (ra + rb) * len;  // exact on a linear piece
    }
    return false;
  });
  return sum;
}

double DensityProfile::invert_column(double h0, double mu, double target) const {
  if (target <= 0) return 0.0;
  double remaining = target, result = kInf;
  for_each_piece(h0, mu, kInf, [&](double ta, double tb, double ra, double rb) {
    if (kind == Kind::Exponential) {
      const double k = mu / scale_height;  // rho(ta + s) = ra exp(-k s)
      if (ra <= 0) return false;
      const double x = remaining * k / ra;  // need 1 - exp(-k s) = x
      double s;
      if (std::abs(x) < 1e-12) s = remaining / ra;
      else if (x >= 1.0) s = kInf;
      else s = -std::log1p(-x) / k;
      if (ta + s <= tb) { result = ta + s; return true; }
      if (std::isfinite(tb)) remaining -= ra * (tb - ta) * one_minus_exp_over(k * (tb - ta));
      return false;
    }
    const double len = tb - ta;
    if (!std::isfinite(len)) {  // the unbounded last piece has constant density
      if (ra > 0) result = ta + remaining / ra;
      return true;
    }
    const double piece = 0.5 * (ra + rb) * len;
    if (piece < remaining) { remaining -= piece; return false; }
    // Solve ra s + (slope/2) s^2 = remaining in the stable root form.
    const double slope = (rb - ra) / len;
    const double disc = std::max(0.0, ra * ra + 2.0 * slope * remaining);
    const double s = 2.0 * remaining / (ra + std::sqrt(disc));
    result = ta + std::min(s, len);
    return true;
  });
  return result;
}

double DensityProfile::max_rho(double h0, double mu, double dt) const {
  double m = 0;
  for_each_piece(h0, mu, dt, [&](double, double, double ra, double rb) {
    m = std::max({m, ra, rb});
    return false;
  });
  return m;
}

}  // namespace bs
