// Isotropic scattering, albedo 1, pencil beam, far from the beam's first
// collisions: the scattered fluence against diffusion theory.
//
// In an unbounded medium of albedo 1 every photon walks forever and the
// fluence near the source owes a share ~ R/D to excursions beyond distance D,
// so no finite-cost unbiased Monte Carlo reaches the unbounded answer (roulette
// turns the returns into rare heavy weights). The test therefore ends the
// medium at a world sphere of radius R_w = 30 mean free paths about the
// source, far outside the tested bins, and uses the diffusion-theory point
// source in a sphere with the vacuum boundary extrapolated by 0.7104 mfp
// (Milne), by the method of images (exact for the Laplace equation):
//   G(x, y) = 3 sigma_t / (4 pi) [1/|x - y| - (R_e / |y|) / |x - y*|],  y* = y R_e^2 / |y|^2,
// D = 1 / (3 sigma_t) for isotropic scattering. Each collision re-emits
// isotropically, so the scattered light is the sum of G over the first
// collisions, Psi(x) = int_0^R_w sigma_t e^{-sigma_t z'} G(x, z' e_z) dz'.
// Stated tolerance: 3% of the diffusion value plus 4 standard errors, on the
// bins at least 5 mfp from the first collisions (transport transients decay
// like exp(-sigma_t R)).
#include <catch2/catch.hpp>
#include <cmath>

#include "references.h"
#include "pc_test_util.h"
#include "photon_count/photon_count.h"

using namespace bs;
using namespace bs::pc;

namespace {
constexpr double kRw = 30.0;  // world radius, mfp
}  // namespace

TEST_CASE("isotropic albedo-1 scattering far from the source against diffusion theory", "[photon_count][diffusion]") {
  const Scene sc = pct::pencil_scene(1.0, 1.0, {{"type", "isotropic"}}, {16, 8, 12, 6});
  PhotonCountSettings s;
  s.photons = 20000;
  s.seed = 3;
  s.world_radius = kRw;
  s.far_roulette = false;  // no distance roulette: the sphere ends the walks
  const PhotonCountResult r = count_photons(sc, s);
  const PsiGrid& g = sc.psi;
  int tested = 0;
  double worst = 0;
  for (int i = 0; i < g.nz; ++i)
    for (int j = 0; j < g.nr; ++j) {
      // Distance from the bin to the first collisions on the axis, z' in [0, 4].
      const double dz_gap = std::max(0.0, i * g.dz() - 4.0), dist = std::hypot(dz_gap, j * g.dr());
      if (dist < 5.0) continue;
      const size_t b = static_cast<size_t>(i) * g.nr + j;
      const double d = pct::diffusion_sphere_bin(g, i, j, kRw), mc = r.psi.mean[b], se = r.psi.se[b];
      const double excess = (std::abs(mc - d) - 4 * se) / d;
      worst = std::max(worst, excess);
      INFO("bin (" << i << ", " << j << "): photon counting " << mc << " +- " << se << ", diffusion " << d);
      CHECK(std::abs(mc - d) <= 0.03 * d + 4 * se);
      ++tested;
    }
  INFO("worst excess over 4 se, relative to diffusion: " << worst);
  CHECK(tested >= 24);
}
