// Long statistical checks (ctest -L long): the same references as the default
// tests with 10x to 50x the photons, so that smaller biases would show.
#include <catch2/catch.hpp>
#include <cmath>

#include "pc_test_util.h"
#include "photon_count/photon_count.h"
#include "references.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pc;
using nlohmann::json;

using pct::check_z;

// With 4 million photons at B = 1e-4 the 3-D photons resolve what the small-angle
// theory leaves out: the path to depth z is longer by ~ T z^2 / 4 (T = 4 sigma_s B),
// so at z = 8 M0 is lower by sigma_a T z^2 / 4 = 3e-4 relative (measured: 4.6e-4,
// z = -6), and <r^2> is higher by O(T z) = 3e-3. B = 1e-5 shrinks these
// effects tenfold, below this run's standard error.
TEST_CASE("long: Fermi-Eyges M0 and <r^2> with 4 million photons", "[photon_count][fermi-eyges][long]") {
  const double sigma_t = 1.0, albedo = 0.95, B = 1e-5, sigma_s = sigma_t * albedo;
  const Scene sc = pct::pencil_scene(sigma_t, albedo, {{"type", "gaussian"}, {"B", B}}, {8, 16, 0.5, 10});
  PhotonCountSettings s;
  s.photons = 4000000;
  s.seed = 1234;
  const PhotonCountResult r = count_photons(sc, s);
  std::vector<double> m0, r2;
  for (int i = 0; i <= sc.psi.nz; ++i) {
    const double z = i * sc.psi.dz();
    m0.push_back(pct::fermi_eyges_M0(z, sigma_t, sigma_s));
    r2.push_back(pct::fermi_eyges_r2(z, sigma_t, sigma_s, B));
  }
  check_z(r.M0.mean, r.M0.se, m0, "M0");
  check_z(r.r2.mean, r.r2.se, r2, "<r^2>");
}

TEST_CASE("long: mean cosine against Goudsmit-Saunderson with 1 million photons", "[photon_count][goudsmit-saunderson][long]") {
  const std::vector<double> s_at = {0.1, 0.5, 1, 2, 4, 8, 16};
  const Scene sc = pct::pencil_scene(1.0, 1.0, {{"type", "henyey_greenstein"}, {"g", 0.9}}, {20, 10, 20, 10});
  PhotonCountSettings s;
  s.photons = 1000000;
  s.cosine_at = s_at;
  s.max_order = 200;  // orders beyond ~40 cannot reach s = 16 in any appreciable share; exact below
  const PhotonCountResult r = count_photons(sc, s);
  std::vector<double> expect;
  for (double sv : s_at) expect.push_back(std::exp(-0.1 * sv));
  check_z(r.mean_cosine.mean, r.mean_cosine.se, expect, "mean cosine");
}

TEST_CASE("long: diffusion theory with 200000 photons, tolerance 2% + 4 se", "[photon_count][diffusion][long]") {
  const double Rw = 30.0;
  const Scene sc = pct::pencil_scene(1.0, 1.0, {{"type", "isotropic"}}, {16, 8, 12, 6});
  PhotonCountSettings s;
  s.photons = 200000;
  s.world_radius = Rw;
  s.far_roulette = false;
  const PhotonCountResult r = count_photons(sc, s);
  const PsiGrid& g = sc.psi;
  for (int i = 0; i < g.nz; ++i)
    for (int j = 0; j < g.nr; ++j) {
      const double dist = std::hypot(std::max(0.0, i * g.dz() - 4.0), j * g.dr());
      if (dist < 5.0) continue;
      const size_t b = static_cast<size_t>(i) * g.nr + j;
      const double d = pct::diffusion_sphere_bin(g, i, j, Rw);
      INFO("bin (" << i << ", " << j << "): " << r.psi.mean[b] << " +- " << r.psi.se[b] << ", diffusion " << d);
      CHECK(std::abs(r.psi.mean[b] - d) <= 0.02 * d + 4 * r.psi.se[b]);
    }
}
