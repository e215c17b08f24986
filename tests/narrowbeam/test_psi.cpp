// narrowbeam/psi: the three Psi models on the grid. References: the theory's
// M0 and M2 (by quadrature over z, independent of the bin code), an
// independent 3-level quadrature of the once-scattered fluence, and limits.
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/util/error.h"
#include "core/util/quadrature.h"
#include "core/scene/scene.h"
#include "psi/psi_model.h"

namespace {

using nlohmann::json;

bs::Scene make_scene(json medium, json phase, double B_l, json psi, json nb = json::object()) {
  json j = {{"medium", medium},
            {"phase", phase},
            {"beams", {{{"position", {0.5, -1, 2}}, {"direction", {0, 0.6, 0.8}}, {"B_l", B_l}, {"power", 3.0}}}},
            {"psi", psi},
            {"narrowbeam", nb}};
  return bs::parse_scene(j, "test", ".");
}

std::vector<double> run(const std::string& model, const bs::Scene& s, bs::Image* img = nullptr) {
  bs::RunSettings rs;
  rs.quiet = true;
  auto r = bs::nb::make_psi_method(model)->run(s, rs);
  const auto& c = r.out.channel("psi");
  if (img) *img = r.out;
  return std::vector<double>(c.begin(), c.end());
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

// Plane moments of one grid row: sum over annuli of psi * area and psi * int r^2 dA.
void row_moments(const std::vector<double>& psi, const bs::PsiGrid& g, int i, double& m0, double& m2) {
  m0 = m2 = 0;
  for (int j = 0; j < g.nr; ++j) {
    const double r0 = j * g.dr(), r1 = (j + 1) * g.dr();
    m0 += psi[i * g.nr + j] * bs::kPi * (r1 * r1 - r0 * r0);
    m2 += psi[i * g.nr + j] * 0.5 * bs::kPi * (r1 * r1 * r1 * r1 - r0 * r0 * r0 * r0);
  }
}

}  // namespace

TEST_CASE("proposed and direct: radial moments are the theory's M0 and M2 (bin averages over z)", "[psi]") {
  for (const std::string variant : {"paper", "fermi-eyges"}) {
    // Fine r bins to r_max >> beta (6 beta of the paper variant at z = 3) so that
    // sums over annuli are the plane integrals.
    const bs::Scene s = make_scene({{"sigma_t", 1.0}, {"albedo", 0.9}}, {{"type", "gaussian"}, {"B", 0.04}}, 0.003,
                                   {{"z_max", 3.0}, {"nz", 4}, {"r_max", 20.0}, {"nr", 4000}},
                                   {{"m2_variant", variant}, {"axis_samples", 20000}});
    const auto bp = bs::nb::beam_params_for_scene(s, 0, s.psi.z_max);
    const double P = s.beams[0].power();
    for (const std::string model : {"proposed", "direct"}) {
      const auto psi = run(model, s);
      for (int i = 0; i < s.psi.nz; ++i) {
        const double z0 = i * s.psi.dz(), z1 = z0 + s.psi.dz();
        const double M0 = bs::integrate([&](double z) { return bp.at(z).M0; }, z0, z1, 1e-12).value / (z1 - z0);
        const double M2 = bs::integrate([&](double z) { return bp.at(z).M2; }, z0, z1, 1e-12).value / (z1 - z0);
        double m0, m2;
        row_moments(psi, s.psi, i, m0, m2);
        INFO(model << " " << variant << " row " << i);
        CHECK(rel(m0, P * M0) < 2e-6);  // float storage of psi
        CHECK(rel(m2, P * M2) < 1e-3);  // annulus sums: O(dr^2 / <r^2>)
      }
    }
  }
}

TEST_CASE("single: pencil beam, isotropic phase, against an independent quadrature", "[psi][single]") {
  // phi1(x) = int_0^inf dt sigma_s e^{-sigma_t t} (1/4pi) e^{-sigma_t d} / d^2,
  // d^2 = (z - t)^2 + r^2, averaged over the bin by nested adaptive quadrature
  // in (z, r) with the area weight r (a parameterisation the model does not use).
  const bs::Scene s = make_scene({{"sigma_s", 0.6}, {"sigma_a", 0.3}}, {{"type", "isotropic"}}, 0.0,
                                 {{"z_max", 3.0}, {"nz", 3}, {"r_max", 1.5}, {"nr", 3}});
  const auto psi = run("single", s);
  const double ss = 0.6, st = 0.9, P = 3.0;
  auto phi = [&](double z, double r) {
    auto f = [&](double t) {
      const double d2 = (z - t) * (z - t) + r * r;
      return ss * std::exp(-st * t) / (4 * bs::kPi) * std::exp(-st * std::sqrt(d2)) / d2;
    };
    // Split at the closest approach so the peak of width r is seen.
    return bs::integrate(f, 0, z, 1e-10).value + bs::integrate(f, z, z + 60, 1e-10).value;
  };
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double z0 = i * 1.0, r0 = j * 0.5;
      const double v = bs::integrate([&](double z) {
                         return bs::integrate([&](double r) { return 2 * bs::kPi * r * phi(z, r); }, r0, r0 + 0.5,
                                              1e-8).value;
                       }, z0, z0 + 1.0, 1e-7).value /
                       (bs::kPi * ((r0 + 0.5) * (r0 + 0.5) - r0 * r0) * 1.0);
      INFO("bin " << i << "," << j);
      CHECK(rel(psi[i * 3 + j], P * v) < 1e-4);
    }
}

TEST_CASE("single: the homogeneous reduction equals the general 3-D path", "[psi][single]") {
  // A constant density written as a table is not `homogeneous()`, so it takes
  // the general path (directions in (beta, chi), Lambda interpolated in mu,
  // azimuths of x when the table's axis is tilted against the beam); the
  // constant takes the beta-only reduction with the lobe's ring integral. Two
  // different quadratures of the same fluence, on the same bin rule (4 x 4
  // Gauss nodes: the homogeneous 3-node shortcut needs bins under a quarter
  // of the local scale, which this coarse grid does not have).
  const json grid = {{"z_max", 2.0}, {"nz", 2}, {"r_max", 0.4}, {"nr", 2}};
  const json phase = {{"type", "henyey_greenstein"}, {"g", 0.6}};
  const json constant = {{"sigma_t", 1.2}, {"albedo", 0.9}};
  const auto ref = run("single", make_scene(constant, phase, 0.01, grid));
  for (const json& axis : {json{0, 0.6, 0.8}, json{1, 0, 0}}) {  // along the beam, then tilted
    json table = constant;
    table["density"] = {{"type", "table"}, {"h", {-100.0, 100.0}}, {"rho", {1.0, 1.0}}, {"axis", axis}};
    const auto gen = run("single", make_scene(table, phase, 0.01, grid));
    for (size_t k = 0; k < ref.size(); ++k) {
      INFO("axis " << axis.dump() << " bin " << k << ": " << gen[k] << " vs " << ref[k]);
      REQUIRE(ref[k] > 0);
      CHECK(rel(gen[k], ref[k]) < 5e-5);  // measured <= 1e-5 (the general path's fixed direction grid)
    }
  }
}

TEST_CASE("single: sigma_s -> 0 scales linearly, no 0/0", "[psi][single]") {
  auto sc = [](double ss) {
    return make_scene({{"sigma_s", ss}, {"sigma_a", 1.0}}, {{"type", "gaussian"}, {"B", 0.05}}, 0.005,
                      {{"z_max", 2.0}, {"nz", 2}, {"r_max", 0.5}, {"nr", 2}});
  };
  const auto a = run("single", sc(1e-12)), b = run("single", sc(1e-8));
  for (size_t k = 0; k < a.size(); ++k) {
    REQUIRE(a[k] > 0);
    CHECK(rel(b[k] / a[k], 1e4) < 1e-4);
  }
}

TEST_CASE("extreme cases: every model finite and non-negative on every bin, with the right limits", "[psi][extreme]") {
  const json grid = {{"z_max", 4.0}, {"nz", 4}, {"r_max", 1.0}, {"nr", 3}};
  const json gauss = {{"type", "gaussian"}, {"B", 0.05}};
  struct Case {
    std::string what;
    json medium, phase;
    double B_l;
  };
  const std::vector<Case> cases = {
      {"sigma_s = 0 (albedo 0)", {{"sigma_s", 0.0}, {"sigma_a", 1.0}}, gauss, 0.005},
      {"albedo 1", {{"sigma_t", 1.0}, {"albedo", 1.0}}, gauss, 0.005},
      {"B = 1e-8, pencil", {{"sigma_t", 1.0}, {"albedo", 0.9}}, {{"type", "gaussian"}, {"B", 1e-8}}, 0.0},
      {"B = 1e-8, B_l = 1e-8", {{"sigma_t", 1.0}, {"albedo", 0.9}}, {{"type", "gaussian"}, {"B", 1e-8}}, 1e-8},
      {"B = 2", {{"sigma_t", 1.0}, {"albedo", 0.9}}, {{"type", "gaussian"}, {"B", 2.0}}, 0.005},
      {"B_l = 2, HG", {{"sigma_t", 1.0}, {"albedo", 0.9}}, {{"type", "henyey_greenstein"}, {"g", 0.7}}, 2.0},
      {"optical depth 200", {{"sigma_t", 50.0}, {"albedo", 0.95}}, gauss, 0.005},
      {"zero-density layers and a 1e6 jump",
       {{"sigma_t", 1.0}, {"albedo", 0.9},
        {"density", {{"type", "table"}, {"h", {-10, 0.5, 0.5000001, 1.0, 1.0000001, 10}},
                     {"rho", {0.0, 0.0, 1e6, 1e6, 0.0, 0.0}}, {"axis", {0, 0.6, 0.8}}}}},
       gauss, 0.005},
  };
  for (const auto& c : cases) {
    const bs::Scene s = make_scene(c.medium, c.phase, c.B_l, grid);
    for (const std::string& model : bs::nb::psi_model_names()) {
      INFO(c.what << ": " << model);
      std::vector<double> psi;
      REQUIRE_NOTHROW(psi = run(model, s));  // the wrapper throws on NaN, Inf or < 0
      if (c.what.rfind("sigma_s = 0", 0) == 0)
        for (double v : psi) CHECK(v == 0);
      if (c.what == "albedo 1") {
        double mx = 0;
        for (double v : psi) mx = std::max(mx, v);
        CHECK(mx > 0);
      }
    }
  }
}

TEST_CASE("Psi method: layout, metadata and determinism", "[psi]") {
  const bs::Scene s = make_scene({{"sigma_t", 1.0}, {"albedo", 0.9}}, {{"type", "gaussian"}, {"B", 0.05}}, 0.005,
                                 {{"z_max", 4.0}, {"nz", 5}, {"r_max", 1.0}, {"nr", 7}},
                                 {{"m2_variant", "fermi-eyges"}});
  for (const std::string& model : bs::nb::psi_model_names()) {
    const auto m = bs::nb::make_psi_method(model);
    CHECK(m->name() == model);
    CHECK(m->produces_psi());
    CHECK(m->deterministic());
    bs::Image img;
    const auto a = run(model, s, &img);
    CHECK(img.width == 7);
    CHECK(img.height == 5);
    CHECK(img.channels == std::vector<std::string>{"psi"});
    for (const char* k : {"scene", "derived", "seed", "tool", "method", "code_version", "wall_time_s", "preprocess_s",
                          "samples", "m2_variant", "grid", "moments", "accuracy"})
      CHECK(img.meta.count(k) == 1);
    CHECK(img.meta.at("m2_variant") == "fermi-eyges");
    CHECK(run(model, s) == a);
  }
  CHECK_THROWS_AS(bs::nb::make_psi_method("photon_count"), bs::InputError);
}
