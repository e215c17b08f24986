#include "core/physics/density.h"

#include <algorithm>

#include "core/util/table_index.h"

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

TableIndexCache::TableIndexCache() = default;
TableIndexCache::~TableIndexCache() = default;
TableIndexCache::TableIndexCache(const TableIndexCache&) {}
TableIndexCache& TableIndexCache::operator=(const TableIndexCache&) {
  // The profile assigned to has new knots (perhaps in the same buffers).
  const std::lock_guard<std::mutex> lock(mutex_);
  ready_.store(nullptr);
  owner_.reset();
  return *this;
}

const TableIndex& TableIndexCache::get(const std::vector<double>& h, const std::vector<double>& rho) const {
  auto built_from = [&](const TableIndex* p) {
    return p && p->knots() == h.size() && built_h_ == h.data() && built_rho_ == rho.data();
  };
  if (const TableIndex* p = ready_.load(std::memory_order_acquire); built_from(p)) return *p;
  const std::lock_guard<std::mutex> lock(mutex_);
  if (const TableIndex* p = ready_.load(std::memory_order_relaxed); built_from(p)) return *p;
  owner_ = std::make_unique<TableIndex>(h, rho);
  built_h_ = h.data();
  built_rho_ = rho.data();
  ready_.store(owner_.get(), std::memory_order_release);
  return *owner_;
}

namespace {
// The first i in [0, n) with pred(i) false, for pred true then false.
template <class P>
size_t first_false(size_t n, P&& pred) {
  size_t lo = 0, hi = n;
  while (lo < hi) {
    const size_t mid = lo + (hi - lo) / 2;
    if (pred(mid)) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}
}  // namespace

template <class F, class R>
void DensityProfile::for_each_piece(double h0, double mu, double dt, F&& f, R&& run) const {
  // Ray parameter interval inside the slab; h_a is the layer coordinate at ta.
  double ta = 0, tb = dt, h_a = h0;
  if (bounded()) {
    if (std::abs(mu) < 1e-300) {
      if (h0 < h_min || h0 > h_max) return;
    } else {
      double t1 = (h_min - h0) / mu, t2 = (h_max - h0) / mu;
      if (t1 > t2) std::swap(t1, t2);
      if (t1 > ta) {
        ta = t1;
        h_a = mu > 0 ? h_min : h_max;  // exactly the face entered
      }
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
  // The knots crossed inside (ta, tb), [lo, hi) in knot order. The crossing
  // t_k = (h_k - h0) / mu is monotonic in k even after rounding, so binary
  // search finds the same knots as testing each of them.
  const size_t n = knot_h.size();
  auto t_of = [&](size_t k) { return (knot_h[k] - h0) / mu; };
  size_t lo, hi;
  if (mu > 0) {
    lo = first_false(n, [&](size_t k) { return !(t_of(k) > ta); });
    hi = first_false(n, [&](size_t k) { return t_of(k) < tb; });
  } else {
    lo = first_false(n, [&](size_t k) { return !(t_of(k) < tb); });
    hi = first_false(n, [&](size_t k) { return t_of(k) > ta; });
  }
  const double r_a = rho_at_h(std::clamp(h_a, h_min, h_max));
  // The density where a finite piece ends, dt_in past its start at layer
  // coordinate h_in, on the table piece [p - 1, p] (constant outside the
  // table): interpolated by the distance along the ray, not at h0 + mu tb,
  // whose rounding (1e-16 of |h|) a steep piece would turn into 1e-9 of rho.
  auto rho_end = [&](size_t p, double h_in, double dt_in) {
    if (p == 0) return knot_rho.front();
    if (p >= n) return knot_rho.back();
    const double x = std::clamp(((h_in - knot_h[p - 1]) + mu * dt_in) / (knot_h[p] - knot_h[p - 1]), 0.0, 1.0);
    return knot_rho[p - 1] + x * (knot_rho[p] - knot_rho[p - 1]);
  };
  // Past the last knot crossing a table is constant; on an unbounded piece pass
  // its exact tail value (rho_t(prev) is a rounding away from the last knot,
  // which would turn a zero tail into a tiny positive density).
  if (hi <= lo) {
    if (std::isfinite(tb)) f(ta, tb, r_a, rho_end(lo, h_a, tb - ta));
    else f(ta, tb, rho_t(tb), rho_t(tb));
    return;
  }
  // In t order: the partial piece up to the first knot crossed, the whole
  // pieces between the first and the last, the partial piece after the last.
  // At a knot the density is its table value (exact, where h0 + mu t_k would
  // be a rounding away from it: a 1e6 jump over 1e-6 magnifies that).
  const size_t first = mu > 0 ? lo : hi - 1, last = mu > 0 ? hi - 1 : lo;
  const double t_first = t_of(first), t_last = t_of(last);
  if (f(ta, t_first, r_a, knot_rho[first])) return;
  if (hi - lo > 1 && run(lo, hi - 1)) return;
  if (std::isfinite(tb)) f(t_last, tb, knot_rho[last], rho_end(mu > 0 ? hi : lo, knot_h[last], tb - t_last));
  else f(t_last, tb, rho_t(tb), rho_t(tb));
}

namespace {
// int rho over a piece of length len on which rho falls off exponentially,
// rate |mu| / H, from its denser end (the start if mu > 0): never NaN, +inf
// where that end's density overflowed.
double exp_column_from_dense_end(double ra, double rb, double mu, double len, double H) {
  const double r = mu > 0 ? ra : (mu < 0 ? rb : std::max(ra, rb));
  if (!(r > 0)) return 0.0;
  if (std::isinf(r)) return kInf;
  const double x = std::abs(mu) * len / H;
  return x > 1 ? r * (H / std::abs(mu)) * -std::expm1(-x) : r * len * one_minus_exp_over(x);
}
}  // namespace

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
      const double c = ra * len * one_minus_exp_over(mu * len / scale_height);
      // rho(ta) overflowed (inf * 0 = NaN) or underflowed to 0 with a denser
      // end (a scale height of 1e-300): integrate from the denser end.
      sum += (c >= 0 && !(c == 0 && rb > 0)) ? c : exp_column_from_dense_end(ra, rb, mu, len, scale_height);
    } else {
      sum += 0.5 * (ra + rb) * len;  // exact on a linear piece
    }
    return false;
  }, [&](size_t a, size_t b) {
    sum += index().sum(a, b) / std::abs(mu);
    return false;
  });
  return sum;
}

namespace {
// The s in [0, len] at which a piece whose density goes linearly from ra to
// rb over len accumulates `remaining`: ra s + (slope/2) s^2 = remaining, in
// the stable root form.
double solve_linear_piece(double ra, double rb, double len, double remaining) {
  const double slope = (rb - ra) / len;
  const double disc = std::max(0.0, ra * ra + 2.0 * slope * remaining);
  const double s = 2.0 * remaining / (ra + std::sqrt(disc));
  return std::min(s, len);
}
}  // namespace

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
    result = ta + solve_linear_piece(ra, rb, len, remaining);
    return true;
  }, [&](size_t a, size_t b) {
    // The whole pieces: the tree finds the one where the target is reached.
    size_t j = 0;
    const bool found = mu > 0 ? index().find_up(a, b, std::abs(mu), remaining, j)
                              : index().find_down(a, b, std::abs(mu), remaining, j);
    if (!found) return false;
    const size_t in = mu > 0 ? j : j + 1, out = mu > 0 ? j + 1 : j;
    const double t_in = (knot_h[in] - h0) / mu, t_out = (knot_h[out] - h0) / mu;
    result = t_in + solve_linear_piece(knot_rho[in], knot_rho[out], t_out - t_in, remaining);
    return true;
  });
  return result;
}

double DensityProfile::max_rho(double h0, double mu, double dt) const {
  double m = 0;
  for_each_piece(h0, mu, dt, [&](double, double, double ra, double rb) {
    m = std::max({m, ra, rb});
    return false;
  }, [&](size_t a, size_t b) {
    m = std::max(m, index().max_knot(a, b + 1));  // every knot of the run, both ends included
    return false;
  });
  return m;
}

}  // namespace bs
