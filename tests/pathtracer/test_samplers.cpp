// Distribution tests of every distance sampler: chi-square of samples against
// the sampler's own pdf integrated over bins (so sample() and pdf() must
// agree), normalisation of the pdf, and unbiasedness of the light-side beam
// point density on a known volume integral.
#include <catch2/catch.hpp>

#include "core/util/quadrature.h"
#include "pathtracer/beam_line.h"
#include "pathtracer/distance_samplers.h"
#include "pathtracer/truncated_normal.h"
#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;

namespace {

// Chi-square of n samples of `sample` against `pdf` integrated over `bins`
// equal bins of [a, b] (finite interval), pdf normalised over [a, b] to `mass`.
template <class S, class P>
double chi2_of(S&& sample, P&& pdf, double a, double b, int bins, int n, double mass = 1.0) {
  std::vector<double> obs(bins, 0.0), expd(bins, 0.0);
  bs::Sampler s(11, 3, 5);
  for (int i = 0; i < n; ++i) {
    const double x = sample(s.next());
    REQUIRE(x >= a);
    REQUIRE(x <= b);
    const int k = std::min(bins - 1, static_cast<int>((x - a) / (b - a) * bins));
    obs[k] += 1;
  }
  double total = 0;
  for (int k = 0; k < bins; ++k) {
    const double lo = a + (b - a) * k / bins, hi = a + (b - a) * (k + 1) / bins;
    expd[k] = integrate(pdf, lo, hi, 1e-10).value;
    total += expd[k];
  }
  CHECK(total == Approx(mass).epsilon(1e-6));
  for (double& e : expd) e *= n / total;
  return bs::test::chi2_pvalue(obs, expd);
}

}  // namespace

TEST_CASE("normal quantile inverts the tails to full precision", "[pathtracer][sampler]") {
  for (double p : {1e-300, 1e-100, 1e-20, 1e-5, 0.01, 0.2, 0.4999}) {
    const double x = normal_quantile_lower(p);
    CHECK(normal_cdf(x) == Approx(p).epsilon(1e-12));
  }
}

TEST_CASE("truncated normal: chi-square, including 30 sigma in the tail", "[pathtracer][sampler]") {
  struct Case { double mu, sigma, a, b; };
  for (const Case c : {Case{0, 1, -2, 3}, Case{0, 1, 1.5, 4}, Case{0, 1, -6, -2}, Case{1, 1e-3, 1.03, 1.031},
                       Case{0, 0.1, -0.5, -0.05}}) {
    const TruncatedNormal tn(c.mu, c.sigma, c.a, c.b);
    REQUIRE(tn.valid());
    const double p = chi2_of([&](double u) { return tn.sample(u); }, [&](double x) { return tn.pdf(x); }, c.a, c.b, 40,
                             40000);
    INFO("mu " << c.mu << " sigma " << c.sigma << " [" << c.a << ", " << c.b << "] p = " << p);
    CHECK(p > 1e-4);
  }
  CHECK_FALSE(TruncatedNormal(0, 1, 50, 60).valid());  // no representable mass: abstains
}

TEST_CASE("equiangular sampler: chi-square and normalisation", "[pathtracer][sampler]") {
  const Ray r{{0, 0, 0}, normalize(Vec3{1, 0.2, 0})};
  for (const Vec3 light : {Vec3{2, 1, 0.5}, Vec3{-1, 0.3, 0}, Vec3{6, 0.1, 0}}) {
    const Equiangular eq(r, 0.5, 8.0, light);
    REQUIRE(eq.valid());
    const double p = chi2_of([&](double u) { return eq.sample(u); }, [&](double t) { return eq.pdf(t); }, 0.5, 8.0, 50,
                             50000);
    INFO("light " << light.x << "," << light.y << "," << light.z << " p = " << p);
    CHECK(p > 1e-4);
  }
  // An unbounded segment integrates to 1 as well.
  const Equiangular inf(r, 0, kInf, {2, 1, 0});
  CHECK(integrate([&](double t) { return inf.pdf(t); }, 0, 1e3, 1e-12).value +
            integrate([&](double x) { return inf.pdf(1e3 / x) * 1e3 / (x * x); }, 1e-9, 1.0, 1e-12).value ==
        Approx(1.0).epsilon(1e-6));
}

TEST_CASE("beam-profile sampler: chi-square for wide and narrow beams", "[pathtracer][sampler]") {
  const Ray r{{0, -0.02, 5}, normalize(Vec3{0.05, 0.0, -1})};
  for (double B_l : {0.3, 5e-3, 1e-5, 1e-7}) {
    const BeamLight beam({-4, 0, 0}, {1, 0, 0}, B_l, 1.0);
    const BeamProfile bp(r, 0.0, 12.0, beam);
    REQUIRE(bp.valid());
    // Bins over the region holding the mass: +-12 standard deviations in theta.
    const Equiangular eq(r, 0.0, 12.0, beam.position());
    double lo = 12, hi = 0;
    bs::Sampler s(5, 5, 5);
    for (int i = 0; i < 2000; ++i) {
      const double t = bp.sample(s.next());
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
    const double pad = 0.5 * (hi - lo);
    lo = std::max(0.0, lo - pad);
    hi = std::min(12.0, hi + pad);
    const double mass = integrate([&](double t) { return bp.pdf(t); }, lo, hi, 1e-12).value;
    const double p = chi2_of([&](double u) { return bp.sample(u); }, [&](double t) { return bp.pdf(t); }, lo, hi, 40,
                             40000, mass);
    INFO("B_l " << B_l << " p = " << p << " mass " << mass);
    CHECK(p > 1e-4);
    CHECK(mass == Approx(1.0).epsilon(1e-6));
  }
}

TEST_CASE("free-flight pdf matches its sampling in a layered slab", "[pathtracer][sampler]") {
  Medium m;
  m.sigma_t = 0.7;
  m.sigma_s = 0.5;
  m.sigma_a = 0.2;
  m.density.kind = DensityProfile::Kind::Exponential;
  m.density.rho0 = 1.2;
  m.density.scale_height = 2.0;
  m.density.h_min = -1;
  m.density.h_max = 3;
  m.density.axis = {0, 1, 0};
  const Ray r{{0, -2, 0}, normalize(Vec3{1, 1, 0})};
  const FreeFlight ff(m, r);
  const double escape = m.transmittance(r, 0, 1e3);
  // Samples that stay finite, against the pdf over [0, 8] (the slab's extent along r).
  std::vector<double> obs(40, 0.0), expd(40, 0.0);
  bs::Sampler s(3, 1, 4);
  const int n = 40000;
  int escaped = 0;
  const double b = 5 * std::sqrt(2.0) + 1e-9;  // the ray leaves the slab there
  for (int i = 0; i < n; ++i) {
    const double t = ff.sample(s.next());
    if (!std::isfinite(t)) { ++escaped; continue; }
    REQUIRE(t <= b);
    obs[std::min(39, static_cast<int>(t / b * 40))] += 1;
  }
  for (int k = 0; k < 40; ++k)
    expd[k] = n * integrate([&](double t) { return ff.pdf(t); }, b * k / 40, b * (k + 1) / 40, 1e-10).value;
  CHECK(bs::test::chi2_pvalue(obs, expd) > 1e-4);
  const double se = std::sqrt(n * escape * (1 - escape));
  CHECK(std::abs(escaped - n * escape) < 4 * se);
}

TEST_CASE("beam-line points: E[g(y) / pdf(y)] is the integral of g", "[pathtracer][sampler]") {
  // g: a Gaussian blob in the fog (integral pi^1.5 s^3 over volume) for a lobe
  // beam, its line integral along the axis for a pencil beam.
  nlohmann::json j = {{"medium", {{"sigma_t", 1.0}, {"albedo", 0.9}}},
                      {"phase", {{"type", "isotropic"}}},
                      {"beams", nlohmann::json::array({{{"position", {0, 0, 0}}, {"direction", {1, 0, 0}}, {"B_l", 0.05}}})}};
  const Scene sc = ptt::scene_from(j);
  PathTracerOptions o;
  const Geometry geo;
  const TracingContext ctx(sc, geo, o);
  const Vec3 c{2.0, 0.3, -0.2}, x{1.0, 1.5, 0.5};
  const double sg = 0.6;
  auto g = [&](const Vec3& y) { return std::exp(-dot(y - c, y - c) / (sg * sg)); };
  for (double B_l : {0.05, 0.0}) {
    const BeamLight beam({0, 0, 0}, {1, 0, 0}, B_l, 1.0);
    const BeamLine line(ctx, beam);
    bs::Sampler s(9, 9, 9);
    const int n = 200000;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; ++i) {
      const LinePoint p = line.sample(x, s);
      const double v = p.pdf > 0 ? g(p.y) / p.pdf : 0.0;
      if (B_l > 0 && p.pdf > 0) CHECK(line.pdf(x, p.y) == Approx(p.pdf).epsilon(1e-9));
      sum += v;
      sum2 += v * v;
    }
    const double mean = sum / n, se = std::sqrt((sum2 / n - mean * mean) / (n - 1));
    double expect;
    if (B_l > 0) {
      // Beam directions cover the blob only partly: the integral is over the
      // whole volume of g times [lobe density > 0], i.e. all of it.
      expect = std::pow(kPi, 1.5) * sg * sg * sg;
    } else {
      expect = integrate([&](double t) { return g({t, 0, 0}); }, 0, 50, 1e-12).value;
    }
    INFO("B_l " << B_l << ": " << mean << " +- " << se << " vs " << expect);
    CHECK(std::abs(mean - expect) < 4.5 * se);
    CHECK(se < 0.05 * expect);
  }
}
