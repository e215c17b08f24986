// The direct (unscattered) light: its fluence per bin and its flux through
// each plane are exp(-tau) exactly in expectation, for a pencil beam in a
// homogeneous and in a layered slab, and for a Gaussian beam.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/physics/gaussian_lobe.h"
#include "core/util/quadrature.h"
#include "pc_test_util.h"
#include "photon_count/photon_count.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pc;
using nlohmann::json;

namespace {

void check_z(const std::vector<double>& x, const std::vector<double>& se, const std::vector<double>& e) {
  // A rounding-level allowance: bins every photon crosses alike (vacuum, plane 0)
  // have a standard error of rounding size.
  std::vector<double> se_e(e.size());
  for (size_t i = 0; i < e.size(); ++i) se_e[i] = 1e-12 * std::abs(e[i]) + 1e-15;
  const bs::test::ZTestResult z = bs::test::z_test(x, se, e, se_e, 1e-3, 1e-12);
  INFO(z.message);
  CHECK(z.pass);
}

// Expected direct fluence and plane flux of a pencil beam for optical depth tau(z).
void check_pencil(const PhotonCountResult& r, const std::function<double(double)>& tau) {
  const PsiGrid& g = r.grid;
  std::vector<double> expect(r.direct().mean.size(), 0.0), flux(g.nz + 1);
  for (int i = 0; i < g.nz; ++i) {
    const double lo = i * g.dz(), hi = (i + 1) * g.dz();
    const double len = integrate([&](double z) { return std::exp(-tau(z)); }, lo, hi, 1e-13).value;
    expect[static_cast<size_t>(i) * g.nr] = len / (kPi * g.dr() * g.dr() * g.dz());
  }
  for (int i = 0; i <= g.nz; ++i) flux[i] = std::exp(-tau(i * g.dz()));
  check_z(r.direct().mean, r.direct().se, expect);
  check_z(r.M0_order[0].mean, r.M0_order[0].se, flux);
  // The unscattered pencil stays on the axis: its M2 is exactly 0.
  for (double m2 : r.M2_order[0].mean) CHECK(m2 == 0.0);
}

}  // namespace

TEST_CASE("direct light of a pencil beam, homogeneous medium", "[photon_count][direct]") {
  const Scene sc = pct::pencil_scene(1.0, 0.5, {{"type", "henyey_greenstein"}, {"g", 0.7}}, {4, 8, 1, 4});
  PhotonCountSettings s;
  s.photons = 100000;
  s.seed = 5;
  const PhotonCountResult r = count_photons(sc, s);
  check_pencil(r, [](double z) { return z; });
}

TEST_CASE("direct light in a layered slab along a tilted beam", "[photon_count][direct]") {
  // Exponential density along the world z axis, slab 3.5 <= h <= 6; the beam
  // starts at h = 3 and climbs at dh/dt = 1/sqrt(3).
  const double rho0 = 2.0, H = 1.5, href = 3.0, mu = 1 / std::sqrt(3.0), sigma_t = 0.8;
  const Scene sc = pct::scene_from(
      {{"medium",
        {{"sigma_t", sigma_t},
         {"albedo", 0.9},
         {"density", {{"type", "exponential"}, {"rho0", rho0}, {"h_ref", href}, {"scale_height", H}}},
         {"slab", {{"z0", 3.5}, {"z1", 6.0}}}}},
       {"phase", {{"type", "isotropic"}}},
       {"beams", json::array({{{"position", {1, 2, 3}}, {"direction", {1, 1, 1}}, {"B_l", 0}, {"power", 2.0}}})},
       {"psi", {{"z_max", 6}, {"nz", 12}, {"r_max", 1}, {"nr", 2}}}});
  PhotonCountSettings s;
  s.photons = 100000;
  s.seed = 9;
  PhotonCountResult r = count_photons(sc, s);
  auto tau = [&](double t) {
    const double a = std::clamp(3.0, 3.5, 6.0), b = std::clamp(3.0 + mu * t, 3.5, 6.0);
    return sigma_t * rho0 * H * (std::exp(-(a - href) / H) - std::exp(-(b - href) / H)) / mu;
  };
  // Power 2: compare per unit power.
  for (auto* t : {&r.order[0], &r.M0_order[0]})
    for (size_t i = 0; i < t->mean.size(); ++i) t->mean[i] /= 2, t->se[i] /= 2;
  check_pencil(r, tau);
}

TEST_CASE("direct light of a Gaussian beam against a quadrature over its angles", "[photon_count][direct]") {
  const double B_l = 0.02;
  const Scene sc = pct::scene_from({{"medium", {{"sigma_t", 1.0}, {"albedo", 0.3}}},
                                     {"phase", {{"type", "isotropic"}}},
                                     {"beams", json::array({{{"position", {0, 0, 0}}, {"direction", {0, 0, 1}},
                                                             {"B_l", B_l}, {"power", 1}}})},
                                     {"psi", {{"z_max", 2}, {"nz", 4}, {"r_max", 0.8}, {"nr", 4}}}});
  PhotonCountSettings s;
  s.photons = 200000;
  s.seed = 13;
  const PhotonCountResult r = count_photons(sc, s);
  const GaussianLobe lobe(B_l);
  const PsiGrid& g = sc.psi;
  std::vector<double> expect(r.direct().mean.size());
  for (int i = 0; i < g.nz; ++i)
    for (int j = 0; j < g.nr; ++j) {
      // Light emitted at angle theta is in the bin for t in the intersection below.
      auto inner = [&](double th) {
        const double c = std::cos(th), sn = std::sin(th);
        double a = i * g.dz() / c, b = (i + 1) * g.dz() / c;
        if (sn > 0) a = std::max(a, j * g.dr() / sn), b = std::min(b, (j + 1) * g.dr() / sn);
        else if (j > 0) return 0.0;
        return b > a ? std::exp(-a) - std::exp(-b) : 0.0;
      };
      const double v = integrate([&](double th) { return 2 * kPi * std::sin(th) * lobe.eval_theta(th) * inner(th); },
                                 0, 0.5 * kPi, 1e-11, 0, 20000).value;
      expect[static_cast<size_t>(i) * g.nr + j] = v / (kPi * g.dr() * g.dr() * (2 * j + 1) * g.dz());
    }
  check_z(r.direct().mean, r.direct().se, expect);
  std::vector<double> flux(g.nz + 1);
  for (int i = 0; i <= g.nz; ++i) {
    const double z = i * g.dz();
    flux[i] = integrate([&](double th) {
                return 2 * kPi * std::sin(th) * lobe.eval_theta(th) * std::exp(-z / std::cos(th));
              }, 0, 0.5 * kPi, 1e-12, 0, 20000).value;
  }
  check_z(r.M0_order[0].mean, r.M0_order[0].se, flux);
}
