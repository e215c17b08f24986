#include "pathtracer/truncated_normal.h"

#include <algorithm>
#include <cmath>

#include "core/util/math.h"

namespace bs::pt {

namespace {
constexpr double kInvSqrt2 = 0.70710678118654752440;
constexpr double kSqrt2Pi = 2.50662827463100050242;
}  // namespace

double normal_cdf(double x) { return 0.5 * std::erfc(-x * kInvSqrt2); }
double normal_sf(double x) { return 0.5 * std::erfc(x * kInvSqrt2); }

double normal_quantile_lower(double p) {
  if (!(p > 0)) return -kInf;
  if (p > 0.5) return -normal_quantile_lower(1.0 - p);
  if (p == 0.5) return 0.0;
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  }
  // Halley steps on the relative residual of the lower tail (erfc keeps it exact there).
  for (int i = 0; i < 2; ++i) {
    const double e = normal_cdf(x) - p;
    const double u = e * kSqrt2Pi * std::exp(0.5 * x * x);
    x = x - u / (1.0 + 0.5 * x * u);
  }
  return x;
}

TruncatedNormal::TruncatedNormal(double mu, double sigma, double a, double b)
    : mu_(mu), sigma_(sigma), a_(a), b_(b) {
  if (!(sigma > 0) || !(b > a)) return;
  xa_ = (a - mu) / sigma;
  xb_ = (b - mu) / sigma;
  if (xa_ >= 0) {  // right of the mean: invert the upper tail
    side_ = 1;
    ta_ = normal_sf(xa_);
    tb_ = normal_sf(xb_);
    mass_ = ta_ - tb_;
  } else if (xb_ <= 0) {  // left of the mean: invert the lower tail
    side_ = -1;
    ta_ = normal_cdf(xa_);
    tb_ = normal_cdf(xb_);
    mass_ = tb_ - ta_;
  } else {
    side_ = 0;
    ta_ = normal_cdf(xa_);  // lower tail left out
    tb_ = normal_sf(xb_);   // upper tail left out
    mass_ = 1.0 - ta_ - tb_;
  }
  if (!(mass_ > 1e-300) || !std::isfinite(mass_)) mass_ = 0;
}

double TruncatedNormal::sample(double u) const {
  double x;
  if (side_ == 1) {
    x = -normal_quantile_lower(ta_ - u * mass_);
  } else if (side_ == -1) {
    x = normal_quantile_lower(ta_ + u * mass_);
  } else {
    const double lower = ta_ + u * mass_;  // Phi(x)
    x = lower <= 0.5 ? normal_quantile_lower(lower) : -normal_quantile_lower(tb_ + (1.0 - u) * mass_);
  }
  return std::clamp(mu_ + sigma_ * x, a_, b_);
}

double TruncatedNormal::pdf(double x) const {
  if (!(mass_ > 0) || x < a_ || x > b_) return 0.0;
  const double z = (x - mu_) / sigma_;
  return std::exp(-0.5 * z * z) / (kSqrt2Pi * sigma_ * mass_);
}

}  // namespace bs::pt
