// The path tracer's Gaussian phase evaluation without acos
// (pathtracer/gaussian_phase_fast.h): its stated error bound measured over the
// whole range of the chords against a long-double reference, and the
// sample / eval / pdf triplet: sampled angles against the FAST eval by a
// chi-square, for narrow and wide lobes.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/util/quadrature.h"
#include "pathtracer/gaussian_phase_fast.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;

namespace {

constexpr double kBound = 2e-15;  // gaussian_phase_fast.h's stated relative bound on theta^2

// Exact theta^2 in long double from the chord x = |a - b|^2 of unit vectors
// (y = 4 - x exactly in this reference), each side from its well-conditioned end.
long double exact_theta_sq(long double x, long double y) {
  const long double th = x <= 2 ? 2 * std::asin(std::sqrt(x) / 2) : std::acos(-1.0L) - 2 * std::asin(std::sqrt(y) / 2);
  return th * th;
}

double rel_err(double x) {  // x in [0, 4], y = 4 - x (as exact as doubles allow: both given)
  const double y = 4 - x;
  const long double e = exact_theta_sq(x, y), a = theta_sq_from_chords(x, y);
  return e == 0 ? static_cast<double>(std::abs(a)) : static_cast<double>(std::abs(a - e) / e);
}

}  // namespace

TEST_CASE("fast theta^2: within its stated bound over the whole range of the chord", "[pathtracer][phase]") {
  double worst = 0, at = 0;
  auto probe = [&](double x) {
    const double e = rel_err(x);
    if (e > worst) worst = e, at = x;
  };
  // Dense sweep in x = 2 (1 - mu) in [0, 4], uniform ...
  const int n = 2000000;
  for (int k = 0; k <= n; ++k) probe(4.0 * k / n);
  // ... and geometric toward both ends (theta -> 0 and theta -> pi), where
  // acos would lose half the digits.
  for (double t = 1e-300; t < 1; t *= 1.01) probe(t), probe(4 - t);
  // Each region's edges and their neighbours.
  for (double e : {0.0, 1.0, 3.0, 4.0}) probe(e), probe(std::nextafter(e, 5.0)), probe(std::nextafter(e, -1.0));
  INFO("worst relative error " << worst << " at x = " << at);
  CHECK(worst <= kBound);
  // The edge cases themselves: mu = 1 (x = 0) is theta = 0 exactly; mu = -1 (y = 0) is pi^2.
  CHECK(theta_sq_from_chords(0.0, 4.0) == 0.0);
  CHECK(std::abs(theta_sq_from_chords(4.0, 0.0) - kPi * kPi) <= kBound * kPi * kPi);
  // From unit vectors: the same two ends and one in every region (to the
  // rounding of b's construction, ~1e-16 in theta).
  const Vec3 a = normalize(Vec3(0.3, -0.5, 0.81));
  CHECK(theta_sq_between(a, a) == 0.0);
  CHECK(std::abs(theta_sq_between(a, -a) - kPi * kPi) <= 4 * kBound * kPi * kPi);
  const Frame f(a);
  for (double th : {1e-8, 0.3, 1.0, 1.2, 2.0, 2.5, 3.1, kPi - 1e-8}) {
    const Vec3 b = f.to_world({std::sin(th), 0.0, std::cos(th)});
    INFO("theta " << th);
    CHECK(std::abs(std::sqrt(theta_sq_between(a, b)) - th) <= 1e-15 * th + 1e-15);
  }
}

TEST_CASE("fast Gaussian phase: samples against its own eval (chi-square), eval against the lobe", "[pathtracer][phase][stat]") {
  const Vec3 wi = normalize(Vec3(0.3, -0.5, 0.81));
  const Frame f(wi);
  const double Bs[] = {1e-4, 0.05, 2.0};
  const double alpha = 1e-3 / 3;  // Sidak-like split over the three widths
  for (double B : Bs) {
    const auto exact = make_gaussian_phase(B);
    const auto fast = make_fast_phase(*exact);
    REQUIRE(fast);
    // The fast eval as a function of theta, through directions as the tracer sees them.
    auto p_fast = [&](double th) { return fast->eval(wi, f.to_world({std::sin(th), 0.0, std::cos(th)})); };
    double worst = 0;
    for (int k = 1; k < 2000; ++k) {
      const double th = std::min(kPi, 12 * std::sqrt(B)) * k / 2000;
      const double e = exact->eval_theta(th);
      if (e > 1e-250) worst = std::max(worst, std::abs(p_fast(th) - e) / e);
    }
    INFO("B " << B << ": worst relative difference fast vs lobe " << worst);
    CHECK(worst < 1e-11);  // theta^2/(4B) x 2e-15 with theta^2/(4B) <= 36 here, plus the direction's rounding
    // Chi-square of sampled theta in bins against 2 pi sin(theta) p_fast(theta).
    const double hi = std::min(kPi, 8 * std::sqrt(B));
    const int bins = 60, n = 200000;
    std::vector<double> obs(bins, 0.0), expd(bins, 0.0);
    Sampler s(7, 1, 2);
    for (int i = 0; i < n; ++i) {
      const double th = angle_between(wi, fast->sample(wi, s).wo);
      if (th < hi) obs[std::min(bins - 1, static_cast<int>(th / hi * bins))] += 1;
    }
    for (int k = 0; k < bins; ++k)
      expd[k] = n * integrate([&](double t) { return 2 * kPi * std::sin(t) * p_fast(t); }, hi * k / bins,
                              hi * (k + 1) / bins, 1e-10).value;
    const double p = bs::test::chi2_pvalue(obs, expd);
    INFO("chi-square p " << p);
    CHECK(p > alpha);
  }
}
