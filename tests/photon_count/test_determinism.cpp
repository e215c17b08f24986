// Every number is a pure function of (scene, settings, seed): the same for
// any thread count; different seeds give independent estimates; an
// interrupted run returns a valid, balanced partial result with its true count.
#include <catch2/catch.hpp>

#include "core/util/error.h"
#include "core/util/interrupt.h"
#include "pc_test_util.h"
#include "photon_count/photon_count.h"

using namespace bs;
using namespace bs::pc;

namespace {

Scene test_scene() {
  return pct::scene_from({{"medium", {{"sigma_t", 1.0}, {"albedo", 0.95}, {"slab", {{"z0", 0.0}, {"z1", 5.0}}}}},
                          {"phase", {{"type", "henyey_greenstein"}, {"g", 0.8}}},
                          {"beams", nlohmann::json::array({{{"position", {0, 0, 0}}, {"direction", {0, 0, 1}},
                                                            {"B_l", 0.01}, {"power", 1}}})},
                          {"psi", {{"z_max", 5}, {"nz", 20}, {"r_max", 2}, {"nr", 16}}}});
}

}  // namespace

TEST_CASE("bit-identical results for 1 and 2 threads", "[photon_count][determinism]") {
  const Scene sc = test_scene();
  PhotonCountSettings s;
  s.photons = 30000;
  s.batch_photons = 1000;
  s.seed = 77;
  s.cosine_at = {0.5, 2.0};
  s.threads = 1;
  const PhotonCountResult a = count_photons(sc, s);
  s.threads = 2;
  const PhotonCountResult b = count_photons(sc, s);
  CHECK(a.photons == b.photons);
  CHECK(a.batches == 30);
  CHECK(a.psi.mean == b.psi.mean);
  CHECK(a.psi.se == b.psi.se);
  for (int o = 0; o < 5; ++o) {
    CHECK(a.order[o].mean == b.order[o].mean);
    CHECK(a.order[o].se == b.order[o].se);
  }
  CHECK(a.M0.mean == b.M0.mean);
  CHECK(a.r2.se == b.r2.se);
  CHECK(a.totals_mean == b.totals_mean);
  CHECK(a.totals_se == b.totals_se);
  CHECK(a.mean_cosine.mean == b.mean_cosine.mean);
  s.seed = 78;
  const PhotonCountResult c = count_photons(sc, s);
  CHECK(a.psi.mean != c.psi.mean);
}

TEST_CASE("psi is the sum of the orders, order by order", "[photon_count][determinism]") {
  PhotonCountSettings s;
  s.photons = 5000;
  const PhotonCountResult r = count_photons(test_scene(), s);
  for (size_t b = 0; b < r.psi.mean.size(); ++b) {
    const double sum = r.order[1].mean[b] + r.order[2].mean[b] + r.order[3].mean[b] + r.order[4].mean[b];
    REQUIRE(r.psi.mean[b] == Approx(sum).epsilon(1e-12).margin(1e-300));
  }
}

TEST_CASE("an interrupted run returns what was done, balanced", "[photon_count][interrupt]") {
  const Scene sc = test_scene();
  PhotonCountSettings s;
  s.photons = 100000000;  // far more than can finish before the interrupt
  s.batch_photons = 4096;
  const PhotonCountResult r = pct::count_interrupted(sc, s, 300);
  CHECK(r.interrupted);
  CHECK(r.photons < s.photons);
  CHECK(pct::all_finite(r.psi.mean));
  if (r.photons > 0) {
    CHECK(r.total("launched") == 1.0);
    CHECK(std::abs(r.energy_balance()) < 1e-12);
  }
}

TEST_CASE("the relative-error stop rule stops once the inner bins reach it", "[photon_count][stop]") {
  PhotonCountSettings s;
  s.photons = 10000000;
  s.rel_error = 0.2;
  const PhotonCountResult r = count_photons(test_scene(), s);
  CHECK(r.photons < s.photons);
  CHECK(r.batches >= 16);
  std::vector<double> rel;
  for (int i = 0; i < r.grid.nz; ++i)
    for (int j = 0; j < (r.grid.nr + 1) / 2; ++j) {
      const size_t b = static_cast<size_t>(i) * r.grid.nr + j;
      if (r.psi.mean[b] > 0) rel.push_back(r.psi.se[b] / r.psi.mean[b]);
    }
  std::nth_element(rel.begin(), rel.begin() + static_cast<long>(rel.size() / 2), rel.end());
  CHECK(rel[rel.size() / 2] <= 0.2);
}

TEST_CASE("bad settings are refused before any work", "[photon_count][input]") {
  const Scene sc = test_scene();
  PhotonCountSettings s;
  s.roulette_survival = 0;
  CHECK_THROWS_AS(count_photons(sc, s), InputError);
  s = {};
  s.cosine_at = {2, 1};
  CHECK_THROWS_AS(count_photons(sc, s), InputError);
  s = {};
  s.rel_error = -1;
  CHECK_THROWS_AS(count_photons(sc, s), InputError);
}
