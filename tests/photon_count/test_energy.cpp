// Energy is accounted for to rounding, every number is finite at albedo 0
// and 1, and the totals match exact answers where there are some.
#include <catch2/catch.hpp>
#include <cmath>

#include "pc_test_util.h"
#include "photon_count/photon_count.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pc;
using nlohmann::json;

namespace {

json slab_scene(double albedo, const json& phase, double thickness = 3.0) {
  return {{"medium", {{"sigma_t", 1.0}, {"albedo", albedo}, {"slab", {{"z0", 0.0}, {"z1", thickness}}}}},
          {"phase", phase},
          {"beams", pct::pencil_beam()},
          {"psi", {{"z_max", 4}, {"nz", 16}, {"r_max", 2}, {"nr", 8}}}};
}

void check_finite_and_balanced(const PhotonCountResult& r) {
  for (const Tally* t : {&r.psi, &r.order[0], &r.order[1], &r.order[2], &r.order[3], &r.order[4], &r.M0, &r.M2, &r.r2}) {
    CHECK(pct::all_finite(t->mean));
    CHECK(pct::all_finite(t->se));
  }
  CHECK(pct::all_finite(r.totals_mean));
  CHECK(pct::all_finite(r.totals_se));
  INFO("energy balance residual " << r.energy_balance() << ", launched " << r.total("launched"));
  CHECK(std::abs(r.energy_balance()) <= 1e-13 * r.total("launched"));
}

// Runs `photons` of sc with weight and with analog absorption; each result
// must be finite and balanced, then pass check(r).
template <class Check>
void for_both_absorptions(const Scene& sc, uint64_t photons, Check check) {
  for (Absorption a : {Absorption::Weight, Absorption::Analog}) {
    INFO((a == Absorption::Weight ? "weight" : "analog") << " absorption");
    PhotonCountSettings s;
    s.photons = photons;
    s.absorption = a;
    const PhotonCountResult r = count_photons(sc, s);
    check_finite_and_balanced(r);
    check(r);
  }
}

}  // namespace

TEST_CASE("energy balance in a slab, weight and analog absorption", "[photon_count][energy]") {
  const Scene sc = pct::scene_from(slab_scene(0.95, {{"type", "henyey_greenstein"}, {"g", 0.9}}));
  for_both_absorptions(sc, 20000, [](const PhotonCountResult& r) {
    CHECK(r.total("launched") == 1.0);
    CHECK(r.total("escaped_z1") > 0.3);
    CHECK(r.total("escaped_z0") > 0.0);
    CHECK(r.total("escaped_elsewhere") == 0.0);
  });
}

TEST_CASE("albedo 0: only the direct light, transmission exp(-tau) exactly", "[photon_count][energy]") {
  const Scene sc = pct::scene_from(slab_scene(0.0, {{"type", "isotropic"}}, 2.0));
  for_both_absorptions(sc, 50000, [](const PhotonCountResult& r) {
    for (double v : r.psi.mean) CHECK(v == 0.0);
    CHECK(r.total("escaped_z0") == 0.0);
    const auto z = bs::test::z_test({r.total("escaped_z1")}, {r.total_se("escaped_z1")}, {std::exp(-2.0)});
    INFO(z.message);
    CHECK(z.pass);
  });
}

TEST_CASE("albedo 1 in an unbounded medium ends by unbiased roulette, finite everywhere", "[photon_count][energy]") {
  const Scene sc = pct::pencil_scene(1.0, 1.0, {{"type", "isotropic"}}, {3, 6, 2, 4});
  PhotonCountSettings s;
  s.photons = 5000;
  s.roulette_margin = 1.0;
  const PhotonCountResult r = count_photons(sc, s);
  check_finite_and_balanced(r);
  CHECK(r.total("absorbed") == 0.0);
  // Nothing is absorbed and nothing escapes: roulette takes it all, net.
  CHECK(r.total("roulette_killed") - r.total("roulette_gained") == Approx(1.0).epsilon(1e-12));
}

TEST_CASE("light escaping through a thinning atmosphere and the order cap are counted", "[photon_count][energy]") {
  const Scene sc = pct::scene_from(
      {{"medium",
        {{"sigma_t", 1.0},
         {"albedo", 0.8},
         {"density", {{"type", "exponential"}, {"rho0", 1.0}, {"h_ref", 0.0}, {"scale_height", 1.0}}}}},
       {"phase", {{"type", "henyey_greenstein"}, {"g", 0.5}}},
       {"beams", pct::pencil_beam()},
       {"psi", {{"z_max", 3}, {"nz", 6}, {"r_max", 2}, {"nr", 4}}}});
  PhotonCountSettings s;
  s.photons = 20000;
  s.max_order = 3;
  const PhotonCountResult r = count_photons(sc, s);
  check_finite_and_balanced(r);
  CHECK(r.total("escaped_elsewhere") > 0.1);
  CHECK(r.total("killed_max_order") > 0.0);
  for (double v : r.order[4].mean) CHECK(v == 0.0);  // nothing scatters a fourth time
  // The unscattered beam escapes with exp(-int_0^inf rho) = exp(-1) in expectation, with scattered light on top.
  CHECK(r.total("escaped_elsewhere") > std::exp(-1.0));
}
