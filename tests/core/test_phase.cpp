// The sampling battery for every phase function over its parameter range:
// normalisation, pdf == eval == sample().value, mean cosine and mean square
// angle against independent quadrature, closed forms and Monte Carlo means,
// and a chi-square test of sampled directions (Sidak over parameter sets).
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <memory>

#include "core/util/error.h"
#include "core/physics/phase.h"
#include "lobe_checks.h"
#include "support/stats.h"

using namespace bs;
using bs::test::sphere_integral;

namespace {

struct PhaseCase {
  std::string label;
  std::shared_ptr<const PhaseFunction> p;
  double scale;  // angular scale of the lobe (rad), for quadrature breakpoints and cells
};

std::vector<PhaseCase> all_cases() {
  std::vector<PhaseCase> c;
  c.push_back({"isotropic", make_isotropic_phase(), 1.0});
  for (double g : {-0.9, -0.3, 0.0, 0.5, 0.9, 0.99})
    c.push_back({fmt::format("hg g={}", g), make_henyey_greenstein_phase(g), std::max(1e-3, 1.0 - std::abs(g))});
  for (double B : {1e-8, 1e-6, 1e-4, 0.01, 0.1, 0.5, 2.0})
    c.push_back({fmt::format("gaussian B={}", B), make_gaussian_phase(B), std::min(1.0, 2.0 * std::sqrt(B))});
  return c;
}

const Vec3 kWi = normalize(Vec3(0.3, -0.5, 0.81));

}  // namespace

TEST_CASE("phase functions are normalised over the sphere", "[phase]") {
  for (const auto& c : all_cases()) {
    INFO(c.label);
    const double n = sphere_integral([&](double t) { return c.p->eval_theta(t); }, c.scale);
    CHECK(n == Approx(1.0).epsilon(1e-10));
  }
}

TEST_CASE("phase mean cosine and mean square angle match independent quadrature", "[phase]") {
  for (const auto& c : all_cases()) {
    INFO(c.label);
    auto p = [&](double t) { return c.p->eval_theta(t); };
    // 1 - <cos> through 2 sin^2(theta/2): no cancellation for B = 1e-8.
    const double omc = sphere_integral(p, [](double t) { return 2 * std::sin(0.5 * t) * std::sin(0.5 * t); }, 0,
                                       kPi, c.scale);
    const double t2 = sphere_integral(p, [](double t) { return t * t; }, 0, kPi, c.scale);
    CHECK(1.0 - c.p->mean_cosine() == Approx(omc).epsilon(1e-7).margin(1e-15));
    CHECK(c.p->mean_theta2() == Approx(t2).epsilon(1e-9));
  }
}

TEST_CASE("phase closed forms: HG mean cosine is g, isotropic moments, Gaussian <theta^2> -> 4B", "[phase]") {
  for (double g : {-0.9, -0.3, 0.0, 0.5, 0.9, 0.99}) {
    auto p = make_henyey_greenstein_phase(g);
    const double scale = std::max(1e-3, 1.0 - std::abs(g));
    const double mc = sphere_integral([&](double t) { return p->eval_theta(t); }, [](double t) { return std::cos(t); },
                                      0, kPi, scale);
    INFO("g = " << g);
    CHECK(mc == Approx(g).margin(1e-10));
    CHECK(p->mean_cosine() == g);
    CHECK(p->equivalent_B() == Approx(0.5 * (1 - g)));
  }
  auto iso = make_isotropic_phase();
  CHECK(iso->mean_cosine() == 0.0);
  CHECK(iso->mean_theta2() == Approx(kPi * kPi / 2 - 2).epsilon(1e-15));
  // Small B: with sin(theta) = theta - theta^3/6 + theta^5/120 the Rayleigh
  // moments give <theta^2> = 4B (1 - 2B/3 + 4B^2/45 + O(B^3)).
  for (double B : {1e-8, 1e-6, 1e-4, 0.01}) {
    auto p = make_gaussian_phase(B);
    INFO("B = " << B);
    const double ratio = p->mean_theta2() / (4 * B);
    CHECK(std::abs(ratio - (1 - 2 * B / 3 + 4 * B * B / 45)) <= 2 * B * B * B + 1e-12);
    CHECK(std::abs(ratio - 1) <= B);  // <theta^2> = 4B to first order
    CHECK(p->equivalent_B() == B);
    // 1 - <cos> = <theta^2>/2 - <theta^4>/24 + ... = 2B (1 - 2B + ...) for small B
    CHECK(std::abs((1 - p->mean_cosine()) / (2 * B) - 1) <= 3 * B + 1e-7);
  }
}

TEST_CASE("phase sample(): pdf == eval == value, unit directions", "[phase]") {
  for (const auto& c : all_cases()) {
    INFO(c.label);
    int bad_unit = 0, bad_pdf = 0, bad_eval = 0;
    for (const Vec3& wi : {kWi, Vec3(0, 0, 1), Vec3(0, 0, -1), normalize(Vec3(1e-9, 0, -1))}) {
      for (uint64_t k = 0; k < 2000; ++k) {
        Sampler s(7, k);
        const PhaseSample ps = c.p->sample(wi, s);
        if (std::abs(length(ps.wo) - 1) > 1e-14) ++bad_unit;
        if (ps.pdf != ps.value) ++bad_pdf;
        const double e = c.p->eval(wi, ps.wo);
        if (!(std::abs(e - ps.value) <= 1e-9 * ps.value + 1e-300) || e != c.p->pdf(wi, ps.wo)) ++bad_eval;
      }
    }
    CHECK(bad_unit == 0);
    CHECK(bad_pdf == 0);
    CHECK(bad_eval == 0);
  }
}

TEST_CASE("phase samples: chi-square in (cos theta, phi) cells and Monte Carlo moments", "[phase][stat]") {
  const auto cases = all_cases();
  const size_t n = 400000;
  const double alpha = bs::test::sidak_alpha(1e-3, cases.size());
  std::vector<double> x, se, e;
  std::vector<std::string> labels;
  for (size_t ci = 0; ci < cases.size(); ++ci) {
    const auto& c = cases[ci];
    const auto st = bs::test::direction_stats([&](double t) { return c.p->eval_theta(t); }, c.scale, kWi,
                                              [&](Sampler& s) { return c.p->sample(kWi, s).wo; }, n, 100 + ci);
    INFO(c.label << ": chi2 p = " << st.chi2_p << " (dof " << st.dof << "), Sidak alpha " << alpha);
    CHECK(st.dof > 100);
    CHECK(st.chi2_p > alpha);
    x.push_back(st.mean_1mcos);
    se.push_back(st.se_1mcos);
    e.push_back(1.0 - c.p->mean_cosine());
    x.push_back(st.mean_t2);
    se.push_back(st.se_t2);
    e.push_back(c.p->mean_theta2());
    labels.push_back(c.label + " 1-cos");
    labels.push_back(c.label + " theta^2");
  }
  const auto z = bs::test::z_test(x, se, e, {}, 1e-3);
  INFO(z.message << " [" << labels[z.worst_index] << "]");
  CHECK(z.pass);
}

TEST_CASE("phase constructors refuse parameters outside their range", "[phase]") {
  for (double g : {1.0, -1.0, 1.5, std::nan("")}) CHECK_THROWS_AS(make_henyey_greenstein_phase(g), InputError);
  for (double B : {0.0, -1.0, 1e-13, 2e3, std::nan("")}) CHECK_THROWS_AS(make_gaussian_phase(B), InputError);
  CHECK_NOTHROW(make_gaussian_phase(1e-12));
  CHECK_NOTHROW(make_gaussian_phase(1e3));
  CHECK_NOTHROW(make_henyey_greenstein_phase(-0.999999));
}

TEST_CASE("Frame is orthonormal and right-handed for every axis", "[math]") {
  int bad = 0;
  std::vector<Vec3> axes = {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(1, 0, 0), normalize(Vec3(1e-12, 0, -1)),
                            normalize(Vec3(0, -1e-9, -1))};
  for (uint64_t k = 0; k < 1000; ++k) {
    Sampler s(3, k);
    const double z = 1 - 2 * s.next(), ph = 2 * kPi * s.next(), r = std::sqrt(std::max(0.0, 1 - z * z));
    axes.push_back({r * std::cos(ph), r * std::sin(ph), z});
  }
  for (const Vec3& n : axes) {
    const Frame f(n);
    const double err = std::max({std::abs(dot(f.u, f.v)), std::abs(dot(f.u, f.w)), std::abs(dot(f.v, f.w)),
                                 std::abs(length(f.u) - 1), std::abs(length(f.v) - 1),
                                 length(cross(f.u, f.v) - f.w)});
    if (err > 1e-12) ++bad;
    const Vec3 d = normalize(Vec3(0.2, -0.7, 0.4));
    if (length(f.to_world(f.to_local(d)) - d) > 1e-14) ++bad;
  }
  CHECK(bad == 0);
  // angle_between keeps full relative accuracy for tiny and near-pi angles.
  for (double t : {1e-10, 1e-5, 0.3, kPi - 1e-6}) {
    const Vec3 a(0, 0, 1), b(std::sin(t), 0, std::cos(t));
    CHECK(angle_between(a, b) == Approx(t).epsilon(1e-9));
  }
}

TEST_CASE("phase: HG and isotropic sample_theta invert the exact CDF, also for tiny g", "[phase]") {
  // Replaying the sampler's stream gives u; the sampled theta must satisfy
  // P(angle >= theta) = u (HG: u = 1 is forward) or P(angle <= theta) = u (isotropic).
  std::vector<std::pair<double, bool>> cases = {{0.0, true}};  // (g, is HG)
  for (double g : {-0.9, -3e-5, 1e-7, 5e-5, 0.5, 0.99}) cases.push_back({g, true});
  for (const auto& [g, hg] : cases) {
    auto p = hg ? make_henyey_greenstein_phase(g) : make_isotropic_phase();
    const double scale = std::max(1e-3, 1.0 - std::abs(g));
    double worst = 0;
    for (uint64_t k = 0; k < 200; ++k) {
      Sampler s(21, k), replay(21, k);
      const double theta = p->sample_theta(s);
      const double u = replay.next();
      const double G = sphere_integral([&](double t) { return p->eval_theta(t); }, [](double) { return 1.0; }, 0,
                                       theta, scale);
      worst = std::max(worst, std::abs((hg ? 1 - G : G) - u));
    }
    INFO("g = " << g << (hg ? " (HG)" : " (isotropic)") << ": worst |CDF - u| = " << worst);
    CHECK(worst < 1e-9);
  }
  auto iso = make_isotropic_phase();
  double worst = 0;
  for (uint64_t k = 0; k < 200; ++k) {
    Sampler s(22, k), replay(22, k);
    const double theta = iso->sample_theta(s);
    worst = std::max(worst, std::abs(0.5 * (1 - std::cos(theta)) - replay.next()));
  }
  CHECK(worst < 1e-12);
}

TEST_CASE("phase eval(wi, wo) without atan2 agrees with eval_theta at the vectors' angle", "[phase][math]") {
  // Angles on both sides of every branch of angle_between_sq (series below
  // theta = 0.1 and above pi - 0.1, acos between), about three axes.
  std::vector<std::pair<Vec3, Vec3>> pairs;
  for (const Vec3& wi : {kWi, Vec3(0, 0, 1), normalize(Vec3(-1, 2, 1e-7))}) {
    const Frame f(wi);
    for (double th : {1e-9, 1e-5, 0.01, 0.0999, 0.1001, 0.5, 1.0, 2.0, 3.0, kPi - 0.1001, kPi - 0.0999, kPi - 0.01,
                      kPi - 1e-5, kPi - 1e-8})
      for (double phi : {0.0, 1.0, 4.0})
        pairs.push_back({wi, normalize(spherical_direction(f, std::cos(th), std::sin(th), phi))});
  }
  int bad_angle = 0;
  for (const auto& [a, b] : pairs) {
    const double ref = angle_between(a, b);  // the atan2 form, accurate at both ends
    if (!(std::abs(angle_between_sq(a, b) - ref * ref) <= 2e-13 * ref * ref)) ++bad_angle;
  }
  CHECK(bad_angle == 0);
  for (const auto& c : all_cases()) {
    INFO(c.label);
    int bad = 0;
    for (const auto& [a, b] : pairs) {
      const double th = angle_between(a, b), ref = c.p->eval_theta(th);
      // A relative error e in theta^2 moves exp(-theta^2 / 4B) by e theta^2 / 4B.
      const double tol = 1e-12 * std::max(1.0, th * th / (4 * c.p->equivalent_B()));
      if (!(std::abs(c.p->eval(a, b) - ref) <= tol * ref + 1e-300)) ++bad;
    }
    CHECK(bad == 0);
  }
}
