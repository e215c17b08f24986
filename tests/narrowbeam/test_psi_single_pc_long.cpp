// `single` and the M2 variants against photon counting (photon_count/), at a
// fixed seed, by z-tests on photon counting's own standard errors (Sidak over
// the bins). Long: several million photons per case.
#include <catch2/catch.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/scene/scene.h"
#include "photon_count/photon_count.h"
#include "psi/psi_model.h"
#include "support/stats.h"

namespace {

using nlohmann::json;

bs::Scene make_scene(const std::string& phase, double B_l, double albedo, int nz, int nr, double z_max, double r_max) {
  json j = {{"medium", {{"sigma_t", 1.0}, {"albedo", albedo}}},
            {"phase", json::parse(phase)},
            {"beams", {{{"position", {1, 2, 3}}, {"direction", {0.3, -0.4, 1.0}}, {"B_l", B_l}, {"power", 2.0}}}},
            {"psi", {{"beam", 0}, {"z_max", z_max}, {"nz", nz}, {"r_max", r_max}, {"nr", nr}}}};
  return bs::parse_scene(j, "test", ".");
}

std::vector<double> run_psi(const std::string& model, const bs::Scene& s) {
  bs::RunSettings rs;
  rs.quiet = true;
  const auto r = bs::nb::make_psi_method(model)->run(s, rs);
  const auto& c = r.out.channel("psi");
  return std::vector<double>(c.begin(), c.end());
}

void check_single_against_order1(const bs::Scene& s, uint64_t photons) {
  bs::pc::PhotonCountSettings ps;
  ps.photons = photons;
  ps.seed = 7;
  const auto pc = bs::pc::count_photons(s, ps);
  const auto single = run_psi("single", s);
  const auto z = bs::test::z_test(pc.order[1].mean, pc.order[1].se, single, {}, 1e-3);
  INFO(z.message);
  double worst_rel = 0;
  for (size_t k = 0; k < single.size(); ++k)
    if (pc.order[1].se[k] > 0 && pc.order[1].se[k] < 0.05 * pc.order[1].mean[k])
      worst_rel = std::max(worst_rel, std::abs(single[k] / pc.order[1].mean[k] - 1));
  std::printf("single vs order-1 (%s, B_l %g): worst |z| %.2f of %zu bins (threshold %.2f); worst relative "
              "difference in well-resolved bins %.3g\n",
              s.phase->name().c_str(), s.beams[0].B_l(), z.worst_z, z.tested, z.threshold, worst_rel);
  CHECK(z.tested > single.size() / 2);
  CHECK(z.pass);
}

}  // namespace

TEST_CASE("single matches photon counting's order-1 tally: Gaussian phase, Gaussian beam", "[psi][single][pc]") {
  check_single_against_order1(make_scene(R"({"type":"gaussian","B":0.05})", 0.005, 0.95, 8, 8, 4.0, 1.0), 4000000);
}

TEST_CASE("single matches photon counting's order-1 tally: HG phase, pencil beam", "[psi][single][pc]") {
  check_single_against_order1(make_scene(R"({"type":"henyey_greenstein","g":0.8})", 0.0, 0.7, 8, 8, 4.0, 1.0),
                              4000000);
}

TEST_CASE("single matches photon counting's order-1 tally: HG phase, wide beam", "[psi][single][pc]") {
  check_single_against_order1(make_scene(R"({"type":"henyey_greenstein","g":0.5})", 0.05, 0.9, 6, 6, 3.0, 1.5),
                              4000000);
}

TEST_CASE("single matches photon counting's order-1 tally: layered medium tilted against the beam",
          "[psi][single][pc]") {
  // Density layered along world z while the beam points along (0.3, -0.4, 1):
  // no symmetry about the beam axis, so the model averages over azimuth too.
  bs::Scene s = make_scene(R"({"type":"gaussian","B":0.08})", 0.01, 0.9, 4, 4, 3.0, 1.0);
  json j = s.effective;
  j["medium"]["density"] = {{"type", "exponential"}, {"rho0", 1.5}, {"h_ref", 3.0}, {"scale_height", 1.0},
                            {"axis", {0, 0, 1}}};
  check_single_against_order1(bs::parse_scene(j, "test", "."), 4000000);
}

TEST_CASE("fermi-eyges M2/M0 agrees with photon counting at small B; the paper's deviation is reported",
          "[theory][pc]") {
  // Small angles everywhere: B = 1e-4, B_l = 1e-4, so the small-angle theory is
  // exact up to the 3-D effects photon counting keeps (O(B) relative).
  bs::Scene s = make_scene(R"({"type":"gaussian","B":1e-4})", 1e-4, 0.95, 8, 4, 8.0, 1.0);
  bs::pc::PhotonCountSettings ps;
  ps.photons = 2000000;
  ps.seed = 11;
  const auto pc = bs::pc::count_photons(s, ps);
  for (const std::string variant : {"fermi-eyges", "paper"}) {
    s.narrowbeam.m2_variant = *bs::from_string<bs::M2Variant>(variant);
    const auto bp = bs::nb::beam_params_for_scene(s, 0, s.psi.z_max);
    std::vector<double> x, se, e;
    double worst = 0;
    for (int i = 2; i <= s.psi.nz; ++i) {  // planes z_i = i dz, away from z = 0
      const double zi = i * s.psi.dz();
      x.push_back(pc.r2.mean[i]);
      se.push_back(pc.r2.se[i]);
      const auto p = bp.at(zi);
      e.push_back(p.M2 / p.M0);
      worst = std::max(worst, std::abs(e.back() / x.back() - 1));
    }
    // Photon counting is 3-D: r = sum of path pieces times sin(angle), not the
    // angle itself, so the small-angle theory is exact only to O(<theta^2>)
    // relative, <theta^2> = 4 B_l + 4 B sigma_s z (0.3% at z = 8 here). With 2e6
    // photons the standard error (~0.06%) resolves that, so the allowance is
    // the z threshold times se plus 2 <theta^2> of the expected value.
    const double thr = bs::test::z_threshold(1e-3, x.size());
    bool pass = true;
    for (size_t k = 0; k < x.size(); ++k) {
      const double zk = (k + 2) * s.psi.dz();
      const double theta2 = 4 * s.beams[0].B_l() + 4 * s.phase->equivalent_B() * s.medium.sigma_s * zk;
      const double tol = thr * se[k] + 2 * theta2 * e[k];
      if (std::abs(x[k] - e[k]) > tol) pass = false;
    }
    const auto z = bs::test::z_test(x, se, e, {}, 1e-3);
    std::printf("M2/M0 %s vs photon counting at B = 1e-4: worst |z| %.2f (threshold %.2f), worst relative %.3g\n",
                variant.c_str(), z.worst_z, z.threshold, worst);
    if (variant == "fermi-eyges") {
      INFO(z.message);
      CHECK(pass);
    } else {
      // Reported, not hidden: the paper's form overestimates the spread (docs/paper-notes.md).
      CHECK(worst > 0.05);
    }
  }
}
