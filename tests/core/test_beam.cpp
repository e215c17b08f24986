// The beam light's emission: intensity normalised to the power, pdf ==
// pdf_emission == intensity / power, emission directions against the lobe
// (chi-square, moments), and B_l = 0 as a delta direction.
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include "core/physics/beam.h"
#include "core/util/error.h"
#include "lobe_checks.h"
#include "support/stats.h"

using namespace bs;
using bs::test::sphere_integral;

namespace {
const std::vector<double> kBl = {1e-8, 1e-6, 1e-4, 0.01, 0.1, 0.5, 2.0};
const Vec3 kPos(1.5, -2, 0.25);
const Vec3 kDir(-2, 1, 2);  // deliberately not unit
double scale_of(double B) { return std::min(1.0, 2.0 * std::sqrt(B)); }
}  // namespace

TEST_CASE("beam intensity integrates to the power, lobe normalisation and moments", "[beam]") {
  for (double B : kBl) {
    INFO("B_l = " << B);
    const BeamLight b(kPos, kDir, B, 2.5);
    CHECK(length(b.direction() - normalize(kDir)) < 1e-15);
    CHECK_FALSE(b.is_delta());
    const double P = sphere_integral([&](double t) { return b.intensity_theta(t); }, scale_of(B));
    CHECK(P == Approx(2.5).epsilon(1e-10));
    const GaussianLobe& l = *b.lobe();
    const double N = sphere_integral([&](double t) { return std::exp(-t * t / (4 * B)); }, scale_of(B));
    CHECK(l.normalization() == Approx(N).epsilon(1e-10));
    auto p = [&](double t) { return l.eval_theta(t); };
    const double omc = sphere_integral(p, [](double t) { return 2 * std::sin(0.5 * t) * std::sin(0.5 * t); }, 0,
                                       kPi, scale_of(B));
    CHECK(1 - l.mean_cosine() == Approx(omc).epsilon(1e-7));
    CHECK(l.mean_theta2() == Approx(sphere_integral(p, [](double t) { return t * t; }, 0, kPi, scale_of(B)))
                                 .epsilon(1e-9));
  }
}

TEST_CASE("beam emission samples: pdf == pdf_emission, weight == power, intensity consistent", "[beam]") {
  for (double B : kBl) {
    INFO("B_l = " << B);
    const BeamLight b(kPos, kDir, B, 2.5);
    int bad = 0;
    for (uint64_t k = 0; k < 5000; ++k) {
      Sampler s(11, k);
      const EmissionSample e = b.sample_emission(s);
      const double pe = b.pdf_emission(e.w);
      if (std::abs(length(e.w) - 1) > 1e-14) ++bad;
      if (!(std::abs(pe - e.pdf) <= 1e-9 * e.pdf) || !(e.pdf > 0)) ++bad;
      if (e.weight != 2.5) ++bad;
      if (!(std::abs(b.intensity(e.w) - 2.5 * pe) <= 1e-12 * b.intensity(e.w))) ++bad;
    }
    CHECK(bad == 0);
  }
}

TEST_CASE("beam emission directions: chi-square and Monte Carlo moments", "[beam][stat]") {
  const size_t n = 300000;
  const double alpha = bs::test::sidak_alpha(1e-3, kBl.size());
  std::vector<double> x, se, e;
  for (size_t i = 0; i < kBl.size(); ++i) {
    const double B = kBl[i];
    const BeamLight b(kPos, kDir, B, 1.0);
    const auto st = bs::test::direction_stats([&](double t) { return b.lobe()->eval_theta(t); }, scale_of(B), kDir,
                                              [&](Sampler& s) { return b.sample_emission(s).w; }, n, 500 + i);
    INFO("B_l = " << B << ": chi2 p = " << st.chi2_p << " dof " << st.dof << ", alpha " << alpha);
    CHECK(st.dof > 100);
    CHECK(st.chi2_p > alpha);
    x.insert(x.end(), {st.mean_1mcos, st.mean_t2});
    se.insert(se.end(), {st.se_1mcos, st.se_t2});
    e.insert(e.end(), {1 - b.lobe()->mean_cosine(), b.lobe()->mean_theta2()});
  }
  const auto z = bs::test::z_test(x, se, e, {}, 1e-3);
  INFO(z.message);
  CHECK(z.pass);
}

TEST_CASE("beam B_l = 0 is a delta direction carrying all the power", "[beam]") {
  const BeamLight b(kPos, kDir, 0.0, 3.0);
  CHECK(b.is_delta());
  CHECK(b.lobe() == nullptr);
  CHECK(b.B_l() == 0.0);
  for (uint64_t k = 0; k < 100; ++k) {
    Sampler s(1, k);
    const EmissionSample e = b.sample_emission(s);
    CHECK(e.w.x == b.direction().x);
    CHECK(e.w.y == b.direction().y);
    CHECK(e.w.z == b.direction().z);
    CHECK(e.pdf == 0.0);
    CHECK(e.weight == 3.0);
  }
  CHECK(b.intensity(b.direction()) == 0.0);
  CHECK(b.pdf_emission(b.direction()) == 0.0);
  CHECK(b.intensity_theta(0.0) == 0.0);
  CHECK(b.position().x == kPos.x);
}

TEST_CASE("beam constructor refuses bad parameters", "[beam]") {
  CHECK_THROWS_AS(BeamLight(kPos, Vec3(0, 0, 0), 0.01, 1), InputError);
  CHECK_THROWS_AS(BeamLight(kPos, Vec3(std::nan(""), 0, 1), 0.01, 1), InputError);
  CHECK_THROWS_AS(BeamLight(kPos, kDir, -1e-3, 1), InputError);
  CHECK_THROWS_AS(BeamLight(kPos, kDir, 0.01, -1), InputError);
  CHECK_THROWS_AS(BeamLight(kPos, kDir, 1e-14, 1), InputError);  // below the lobe's valid range
}
