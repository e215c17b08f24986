#pragma once
// Standard normal tails and a truncated normal that stays exact far in the
// tails (the beam-profile sampler truncates a Gaussian of width ~1e-3 rad to
// an interval that may lie 30 standard deviations away from its mean).
namespace bs::pt {

double normal_cdf(double x);  // Phi(x), accurate relative to itself for x << 0
double normal_sf(double x);   // 1 - Phi(x), accurate for x >> 0
// Phi^{-1}(p) for 0 < p <= 0.5 (lower tail), to ~1e-15 relative (Acklam's
// rational approximation refined by one Halley step on erfc).
double normal_quantile_lower(double p);

// N(mu, sigma^2) restricted to [a, b] (a < b, either may be infinite).
class TruncatedNormal {
 public:
  TruncatedNormal(double mu, double sigma, double a, double b);
  // false when the interval holds no representable mass (then pdf() == 0).
  bool valid() const { return mass_ > 0; }
  double mass() const { return mass_; }  // Phi(xb) - Phi(xa)
  double sample(double u) const;         // u in [0, 1)
  double pdf(double x) const;            // density over x, 0 outside [a, b]

 private:
  double mu_, sigma_, a_, b_;
  double xa_, xb_;     // standardised bounds
  int side_ = 0;       // +1: interval right of the mean, -1: left, 0: straddles
  double ta_ = 0, tb_ = 0;  // tail masses used for inversion (see sample())
  double mass_ = 0;
};

}  // namespace bs::pt
