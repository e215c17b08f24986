// narrowbeam/theory: M0, M2 (both variants), alpha, beta, r_th, the heuristic
// Psi. Every reference is independent of the code under test: closed forms
// derived here, adaptive quadrature, or the O(n^2) sum.
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/util/quadrature.h"
#include "core/scene/scene.h"
#include "theory/beam_params.h"
#include "theory/heuristic.h"

namespace {

using nlohmann::json;
using bs::M2Variant;

// A scene with the beam along (1, 1, 0)/sqrt2 starting at the origin.
bs::Scene scene_with(json medium, double B, double B_l) {
  json j = {{"medium", medium},
            {"phase", {{"type", "gaussian"}, {"B", B}}},
            {"beams", {{{"position", {0, 0, 0}}, {"direction", {1, 1, 0}}, {"B_l", B_l}, {"power", 1.0}}}}};
  return bs::parse_scene(j, "test", ".");
}

// The layered scene of the M2 convergence tests: an exponential atmosphere tilted 45 degrees.
bs::Scene exponential_scene() {
  const double s2 = 1 / std::sqrt(2.0);
  return scene_with({{"sigma_s", 0.9}, {"sigma_a", 0.1},
                     {"density", {{"type", "exponential"}, {"rho0", 1.0}, {"scale_height", 2.0}, {"axis", {s2, s2, 0}}}}},
                    0.03, 0.002);
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

void check_finite(const bs::nb::BeamParams& bp) {
  for (const auto* v : {&bp.zeta, &bp.M0, &bp.M2, &bp.msr, &bp.alpha, &bp.beta})
    for (double x : *v) {
      REQUIRE(std::isfinite(x));
      REQUIRE(x >= 0);
    }
  for (double x : bp.r_th) REQUIRE(x >= 0);
}

// Layered media along the beam (the density axis is the beam's direction here
// or tilted against it) that the O(n) and O(n^2) paths must agree on.
std::vector<json> layered_media() {
  const double s = 1 / std::sqrt(2.0);
  return {
      {{"sigma_s", 0.95}, {"sigma_a", 0.05}},
      {{"sigma_s", 0.8}, {"sigma_a", 0.3},
       {"density", {{"type", "exponential"}, {"rho0", 2.0}, {"scale_height", 1.5}, {"axis", {s, s, 0}}}}},
      {{"sigma_s", 1.2}, {"sigma_a", 0.1},
       {"density", {{"type", "table"}, {"h", {0, 1, 1.001, 3, 3.5, 6}}, {"rho", {0.2, 0.2, 3.0, 0, 0, 1.0}},
                    {"axis", {1, 0, 0}}}}},
      {{"sigma_s", 0.9}, {"sigma_a", 0.1}, {"slab", {{"z0", -1}, {"z1", 2.0}}}},
  };
}

}  // namespace

TEST_CASE("O(n) M2 equals the O(n^2) quadrature of Eq. 24 to 1e-10, both variants", "[theory]") {
  for (const auto& med : layered_media()) {
    const bs::Scene sc = scene_with(med, 0.03, 0.004);
    const auto m = bs::nb::axis_medium(sc, 0);
    for (const auto v : {M2Variant::Paper, M2Variant::FermiEyges}) {
      const auto bp = bs::nb::compute_beam_params(m, 300, 7.0, v, 1e-4);
      const auto ref = bs::nb::M2_direct(m, bp.z, v);
      check_finite(bp);
      for (size_t i = 1; i < ref.size(); ++i) {
        INFO(med.dump() << " variant " << bs::to_string(v) << " i " << i);
        REQUIRE(rel(bp.M2[i], ref[i]) < 1e-10);
      }
    }
    // The paper's literal F1..F4 about the origin gives the same numbers where
    // it does not cancel (benign media).
    const auto F = bs::nb::M2_running_F(m, 300, 7.0);
    const auto bp = bs::nb::compute_beam_params(m, 300, 7.0, M2Variant::Paper, 1e-4);
    for (size_t i = 1; i < F.size(); ++i) REQUIRE(rel(F[i], bp.M2[i]) < 1e-9);
  }
}

TEST_CASE("M0 is Eq. 22 at every sample, for any step, layered or not", "[theory]") {
  for (const auto& med : layered_media()) {
    const bs::Scene sc = scene_with(med, 0.03, 0.004);
    const auto m = bs::nb::axis_medium(sc, 0);
    const auto bp = bs::nb::compute_beam_params(m, 7, 7.0, M2Variant::Paper, 1e-4);
    for (size_t i = 0; i < bp.z.size(); ++i) {
      const double zeta = m.zeta(bp.z[i]);
      const double M0 = std::exp(-m.sigma_a * zeta) * (1 - std::exp(-m.sigma_s * zeta));
      REQUIRE(bp.M0[i] == Approx(M0).epsilon(1e-13).margin(1e-300));
    }
  }
}

TEST_CASE("uniform medium: M0, M2 against closed forms, both variants", "[theory]") {
  // rho = 1, s = sigma_s. With E = 1 - exp(-s z) and u = z - z':
  //   K1 = int_0^z s e^{-s z'} u dz'   = z - E/s
  //   K2 = int_0^z s e^{-s z'} u^2 dz' = z^2 - 2 z/s + 2 E/s^2
  //   K3 = int_0^z s e^{-s z'} u^3 dz' = z^3 - 3 z^2/s + 6 z/s^2 - 6 E/s^3
  // paper:       M2 = 4 e^{-sigma_a z} [B_l z^2 E + B K2 + s B z^2 K1]   (A-hat = s B (z - z'))
  // fermi-eyges: M2 = 4 e^{-sigma_a z} [B_l z^2 E + B K2 + s B K3 / 3]  (int_{z'}^z s B (z-u)^2 du = s B u^3/3)
  const double s = 0.7, sa = 0.2, B = 0.02, Bl = 0.005;
  const bs::Scene sc = scene_with({{"sigma_s", s}, {"sigma_a", sa}}, B, Bl);
  const auto m = bs::nb::axis_medium(sc, 0);
  for (const auto v : {M2Variant::Paper, M2Variant::FermiEyges}) {
    const auto bp = bs::nb::compute_beam_params(m, 160, 16.0, v, 1e-4);
    for (size_t i = 4; i < bp.z.size(); i += 4) {  // s z from 0.07 to 11
      const double z = bp.z[i], E = 1 - std::exp(-s * z);
      const double K1 = z - E / s, K2 = z * z - 2 * z / s + 2 * E / (s * s);
      const double K3 = z * z * z - 3 * z * z / s + 6 * z / (s * s) - 6 * E / (s * s * s);
      const double X = v == M2Variant::Paper ? s * B * z * z * K1 : s * B * K3 / 3;
      const double M2 = 4 * std::exp(-sa * z) * (Bl * z * z * E + B * K2 + X);
      const double M0 = std::exp(-sa * z) * E;
      INFO("z " << z << " variant " << bs::to_string(v));
      CHECK(rel(bp.M0[i], M0) < 1e-12);
      CHECK(rel(bp.M2[i], M2) < 1e-8);  // the closed forms cancel for small s z
      CHECK(rel(bp.beta[i], std::sqrt(1.5 * M2 / M0)) < 1e-8);
      CHECK(rel(bp.alpha[i], M0 / (std::sqrt(2 * bs::kPi) * bp.beta[i])) < 1e-12);
    }
  }
}

TEST_CASE("M2 converges at second order in the axis step in a layered medium", "[theory]") {
  const bs::Scene sc = exponential_scene();
  const auto m = bs::nb::axis_medium(sc, 0);
  for (const auto v : {M2Variant::Paper, M2Variant::FermiEyges}) {
    const double L = 6.0;
    const double ref = bs::nb::compute_beam_params(m, 1 << 16, L, v, 0).M2.back();
    double prev = 0;
    for (int n = 32; n <= 512; n *= 2) {
      const double err = std::abs(bs::nb::compute_beam_params(m, n, L, v, 0).M2.back() - ref);
      if (prev > 0) {
        INFO("n " << n << " order " << std::log2(prev / err));
        CHECK(prev / err > 3.6);
        CHECK(prev / err < 4.4);
      }
      prev = err;
    }
  }
}

TEST_CASE("layered medium: M2 of both variants against nested adaptive quadrature of the continuous forms",
          "[theory]") {
  // Independent of the running sums and of the swap of integration order used
  // for fermi-eyges: Eq. 24 (with the bracket of docs/paper-notes.md) and the Fermi-Eyges form
  // integrated literally, rho and zeta from the scene's closed forms.
  const bs::Scene sc = exponential_scene();
  const auto m = bs::nb::axis_medium(sc, 0);
  const double L = 5.0;
  for (const auto v : {M2Variant::Paper, M2Variant::FermiEyges}) {
    const auto bp = bs::nb::compute_beam_params(m, 1 << 15, L, v, 0);
    for (double z : {0.5, 2.0, 5.0}) {
      auto bracket = [&](double zp) {
        const double E0 = m.rho(zp) * m.sigma_s * std::exp(-m.sigma_s * m.zeta(zp));
        double X;
        if (v == M2Variant::Paper) {
          X = m.sigma_s * m.B * m.column(zp, z) * z * z;
        } else {
          X = m.sigma_s * m.B *
              bs::integrate([&](double u) { return m.rho(u) * (z - u) * (z - u); }, zp, z, 1e-12).value;
        }
        return E0 * (m.B_l * z * z + m.B * (z - zp) * (z - zp) + X);
      };
      const double ref = 4 * std::exp(-m.sigma_a * m.zeta(z)) * bs::integrate(bracket, 0, z, 1e-12).value;
      INFO("z " << z << " variant " << bs::to_string(v));
      CHECK(rel(bp.at(z).M2, ref) < 1e-7);
    }
  }
}

TEST_CASE("heuristic Psi: plane integral M0 and mean square radius M2/M0 by quadrature", "[theory]") {
  const bs::Scene sc = scene_with({{"sigma_s", 0.95}, {"sigma_a", 0.05}}, 0.05, 0.005);
  const auto bp = bs::nb::compute_beam_params(bs::nb::axis_medium(sc, 0), 400, 8.0, M2Variant::Paper, 1e-4);
  for (size_t i = 5; i < bp.z.size(); i += 15) {
    const double a = bp.alpha[i], b = bp.beta[i];
    // Substitute r = b x: the area element 2 pi r dr cancels the 1/r.
    const double m0 = bs::integrate([&](double x) { return 2 * bs::kPi * a * b * bs::nb::G(x); }, 0, 40, 1e-13).value;
    const double m2 = bs::integrate([&](double x) { return 2 * bs::kPi * a * b * b * b * x * x * bs::nb::G(x); }, 0,
                                    40, 1e-13).value;
    INFO("z " << bp.z[i]);
    CHECK(rel(m0, bp.M0[i]) < 1e-10);
    CHECK(rel(m2 / m0, bp.M2[i] / bp.M0[i]) < 1e-10);
    // The annulus average integrates the same function exactly.
    for (double r0 : {0.0, 0.3 * b, 2.0 * b}) {
      const double r1 = r0 + 0.7 * b;
      const double q = bs::integrate([&](double r) { return 2 * bs::kPi * a * bs::nb::G(r / b); }, r0, r1, 1e-13).value;
      CHECK(rel(bs::nb::psi_heuristic_annulus(a, b, r0, r1), q / (bs::kPi * (r1 * r1 - r0 * r0))) < 1e-11);
    }
    // Thin and far annuli (the code's other branches).
    for (double r0 : {0.01 * b, 5.0 * b, 12.0 * b}) {
      const double r1 = r0 + 0.01 * b;
      const double q = bs::integrate([&](double r) { return 2 * bs::kPi * a * bs::nb::G(r / b); }, r0, r1, 1e-13).value;
      CHECK(rel(bs::nb::psi_heuristic_annulus(a, b, r0, r1), q / (bs::kPi * (r1 * r1 - r0 * r0))) < 1e-10);
    }
    // Boundary tube: Psi(r_th) = psi_th.
    CHECK(rel(bs::nb::psi_heuristic(a, b, bp.r_th[i]), 1e-4) < 1e-9);
  }
}

TEST_CASE("G, log G and r_threshold at the ends of their ranges", "[theory]") {
  CHECK(bs::nb::G(0) == Approx(0.5));
  CHECK(bs::nb::G(1.0) == Approx(0.15865525393145707).epsilon(1e-14));
  for (double x : {0.0, 1.0, 10.0, 30.0, 34.9, 35.1, 50.0, 1e3}) {
    REQUIRE(std::isfinite(bs::nb::log_G(x)));
    if (x < 37) CHECK(bs::nb::log_G(x) == Approx(std::log(bs::nb::G(x))).epsilon(1e-9));
  }
  CHECK(bs::nb::log_G(35.1) < bs::nb::log_G(34.9));
  for (double th : {1e-300, 1e-30, 1e-4, 1.0, 1e10, 1e30}) {
    const double r = bs::nb::r_threshold(0.7, 0.1, th);
    REQUIRE(std::isfinite(r));
    REQUIRE(r > 0);
    if (bs::nb::psi_heuristic(0.7, 0.1, r) > 0)
      CHECK(std::log(bs::nb::psi_heuristic(0.7, 0.1, r)) == Approx(std::log(th)).margin(1e-8));
  }
  CHECK(bs::nb::r_threshold(0, 0.1, 1e-4) == 0);
  CHECK(std::isinf(bs::nb::r_threshold(0.7, 0.1, 0)));
}

TEST_CASE("stiff and extreme cases: finite, non-negative, right limits", "[theory][extreme]") {
  auto run = [](json med, double B, double B_l, double L, M2Variant v = M2Variant::Paper) {
    const bs::Scene sc = scene_with(med, B, B_l);
    auto bp = bs::nb::compute_beam_params(bs::nb::axis_medium(sc, 0), 200, L, v, 1e-4);
    check_finite(bp);
    return bp;
  };
  for (const auto v : {M2Variant::Paper, M2Variant::FermiEyges}) {
    SECTION("sigma_s -> 0: M0, M2 -> 0 linearly, beta finite, no 0/0") {
      const auto a = run({{"sigma_s", 1e-12}, {"sigma_a", 1.0}}, 0.05, 0.005, 4, v);
      const auto b = run({{"sigma_s", 1e-6}, {"sigma_a", 1.0}}, 0.05, 0.005, 4, v);
      CHECK(a.M0.back() > 0);
      CHECK(rel(a.M0.back() / 1e-12, b.M0.back() / 1e-6) < 1e-5);
      CHECK(rel(a.beta.back(), b.beta.back()) < 1e-5);  // the spread does not depend on sigma_s -> 0
      const auto c = run({{"sigma_s", 0.0}, {"sigma_a", 1.0}}, 0.05, 0.005, 4, v);  // albedo 0
      CHECK(c.M0.back() == 0);
      CHECK(c.beta.back() == 0);
      CHECK(c.alpha.back() == 0);
      CHECK(c.r_th.back() == 0);
    }
    SECTION("albedo 1: M0 -> 1 - exp(-tau), no absorption") {
      const auto a = run({{"sigma_s", 1.0}, {"sigma_a", 0.0}}, 0.05, 0.005, 40, v);
      CHECK(rel(a.M0.back(), -std::expm1(-40.0)) < 1e-14);
    }
    SECTION("B from 1e-8 to 2 and B_l = 0") {
      for (double B : {1e-8, 1e-4, 0.3, 2.0}) {
        const auto a = run({{"sigma_s", 0.95}, {"sigma_a", 0.05}}, B, 0.0, 8, v);
        const auto b = run({{"sigma_s", 0.95}, {"sigma_a", 0.05}}, 2 * B, 0.0, 8, v);
        CHECK(rel(b.M2.back(), 2 * a.M2.back()) < 1e-12);  // M2 is linear in B for B_l = 0
      }
    }
    SECTION("optical depth 200 and 1e4: M0, M2 underflow or vanish, beta stays the sigma_a-free value") {
      const auto a = run({{"sigma_s", 20.0}, {"sigma_a", 5.0}}, 0.05, 0.005, 8, v);   // tau = 200
      const auto b = run({{"sigma_s", 20.0}, {"sigma_a", 1e-9}}, 0.05, 0.005, 8, v);
      CHECK(a.M0.back() < 1e-15);
      CHECK(rel(a.beta.back(), b.beta.back()) < 1e-12);
      const auto c = run({{"sigma_s", 20.0}, {"sigma_a", 1250.0}}, 0.05, 0.005, 8, v);  // tau = 1e4
      CHECK(c.M0.back() == 0);
      CHECK(c.M2.back() == 0);
      CHECK(rel(c.beta.back(), b.beta.back()) < 1e-12);
      CHECK(c.alpha.back() == 0);
    }
    SECTION("z -> 0: beta -> 0 like z, alpha finite") {
      const auto a = run({{"sigma_s", 0.95}, {"sigma_a", 0.05}}, 0.05, 0.005, 1e-6, v);
      CHECK(a.beta[0] == 0);
      CHECK(a.beta[1] > 0);
      CHECK(rel(a.beta[2] / a.beta[1], 2.0) < 1e-3);
      CHECK(a.alpha[1] > 0);
    }
    SECTION("layers of zero density and jumps of 1e6") {
      json med = {{"sigma_s", 0.9}, {"sigma_a", 0.1},
                  {"density", {{"type", "table"}, {"h", {0, 1, 1.0000001, 2, 2.0000001, 3}},
                               {"rho", {0, 0, 1e6, 1e6, 0, 0}}, {"axis", {1, 0, 0}}}}};
      const auto a = run(med, 0.05, 0.005, 6, v);
      // Before the dense layer (h < 1, z < sqrt2): nothing scattered.
      CHECK(a.M0[20] == 0);
      CHECK(a.beta[20] == 0);
      // Beyond it, light is absorbed to nothing yet the spread is finite.
      CHECK(a.M0.back() == 0);
      CHECK(a.beta.back() > 0);
      CHECK(std::isfinite(a.beta.back()));
    }
  }
}
