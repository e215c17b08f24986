// Small-angle and angular-spread references (docs/paper-notes.md, "Exact references"):
//  * Fermi-Eyges: a pencil beam with a narrow Gaussian phase function (B = 1e-4);
//    the scattered flux M0(z) = exp(-sigma_a z) - exp(-sigma_t z) and its mean square radius
//    <r^2>(z) = M2/M0 with M2 = int_0^z E0(z') e^{-sigma_a (z - z')} 4 [B (z-z')^2 + sigma_s B (z-z')^3 / 3] dz'.
//  * Goudsmit-Saunderson: in an unbounded medium the mean cosine with the
//    beam axis after path length s is exp(-sigma_s (1 - g) s).
#include <catch2/catch.hpp>
#include <cmath>

#include "references.h"
#include "pc_test_util.h"
#include "photon_count/photon_count.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pc;
using nlohmann::json;

using pct::check_z;

TEST_CASE("small-angle limit: M0 and <r^2> of the scattered light against Fermi-Eyges", "[photon_count][fermi-eyges]") {
  const double sigma_t = 1.0, albedo = 0.95, B = 1e-4;
  const double sigma_s = sigma_t * albedo;
  const Scene sc = pct::pencil_scene(sigma_t, albedo, {{"type", "gaussian"}, {"B", B}}, {8, 16, 0.5, 10});
  PhotonCountSettings s;
  s.photons = 200000;
  s.seed = 21;
  const PhotonCountResult r = count_photons(sc, s);
  const int n = sc.psi.nz;
  std::vector<double> m0(n + 1), r2(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double z = i * sc.psi.dz();
    m0[i] = pct::fermi_eyges_M0(z, sigma_t, sigma_s);
    r2[i] = pct::fermi_eyges_r2(z, sigma_t, sigma_s, B);
  }
  check_z(r.M0.mean, r.M0.se, m0, "M0");
  // Plane 0 has no scattered flux, so r2 there is 0 with se 0 on both sides.
  check_z(r.r2.mean, r.r2.se, r2, "<r^2>");
}

TEST_CASE("mean cosine against Goudsmit-Saunderson in an unbounded medium", "[photon_count][goudsmit-saunderson]") {
  const std::vector<double> s_at = {0.25, 0.5, 1, 2, 4, 8};
  struct Case { json phase; double sigma_t, albedo; };
  const std::vector<Case> cases = {{{{"type", "henyey_greenstein"}, {"g", 0.9}}, 1.0, 1.0},
                                   {{{"type", "henyey_greenstein"}, {"g", 0.5}}, 2.0, 0.8},
                                   {{{"type", "henyey_greenstein"}, {"g", -0.3}}, 0.5, 1.0},
                                   {{{"type", "gaussian"}, {"B", 0.05}}, 1.0, 0.95}};
  for (const Case& c : cases) {
    const Scene sc = pct::pencil_scene(c.sigma_t, c.albedo, c.phase, {10, 10, 10, 10});
    PhotonCountSettings s;
    s.photons = 40000;
    s.cosine_at = s_at;
    const PhotonCountResult r = count_photons(sc, s);
    const double g = sc.phase->mean_cosine(), sigma_s = c.sigma_t * c.albedo;
    std::vector<double> expect;
    for (double sv : s_at) expect.push_back(std::exp(-sigma_s * (1 - g) * sv));
    INFO("phase " << c.phase.dump());
    check_z(r.mean_cosine.mean, r.mean_cosine.se, expect, "mean cosine");
  }
}
