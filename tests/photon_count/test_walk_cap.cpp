// Bounded work in stiff media (issue 16, item 10): at sigma_t = 1e9 and albedo 1
// a walk needs ~1e18 collisions to leave a metre-sized grid. The walk cap ends
// it and tallies what it carried; the interrupt and the deadline are polled
// inside the walk. Without the in-walk polls the last two tests never return.
#include <catch2/catch.hpp>

#include "core/util/error.h"
#include "pc_test_util.h"
#include "photon_count/photon_count.h"
#include "photon_count/photon_output.h"

using namespace bs;
using namespace bs::pc;

namespace {

Scene stiff_scene() {
  return pct::pencil_scene(1e9, 1.0, {{"type", "henyey_greenstein"}, {"g", 0.5}}, {1, 4, 0.5, 4});
}

Scene normal_scene() {
  return pct::pencil_scene(1.0, 0.95, {{"type", "henyey_greenstein"}, {"g", 0.8}}, {4, 8, 1, 8});
}

constexpr uint64_t kNever = 1000000000000000ull;  // 1e15 collisions: years of work, i.e. no cap

}  // namespace

TEST_CASE("stiff medium: every walk ends at the cap and its energy is tallied", "[photon_count][walk_cap]") {
  PhotonCountSettings s;
  s.photons = 16;
  s.batch_photons = 4;
  s.max_collisions = 20000;
  const PhotonCountResult r = count_photons(stiff_scene(), s);
  REQUIRE(r.photons == 16);
  // Nothing escapes or is absorbed within 20000 collisions of 1 nm: all of it is capped.
  CHECK(r.total("walk_capped_photons") == 1.0);
  CHECK(r.total("walk_capped") == r.total("launched"));
  CHECK(std::abs(r.energy_balance()) < 1e-12);
  CHECK(r.total("collisions") == 20000.0);
  const nlohmann::json cap = walk_cap_json(r);
  CHECK(cap.at("capped_photons").get<uint64_t>() == 16);
  CHECK(cap.at("capped_energy_fraction").get<double>() == 1.0);
  CHECK(cap.at("max_collisions").get<uint64_t>() == 20000);
  CHECK(nlohmann::json::parse(to_image(r).meta.at("walk_cap")) == cap);
  CHECK(!walk_cap_warning(r).empty());
  PhotonCountSettings bad = s;
  bad.max_collisions = 0;
  CHECK_THROWS_AS(validate(stiff_scene(), bad), InputError);
}

TEST_CASE("normal scene: no walk is capped, and the cap does not change the result", "[photon_count][walk_cap]") {
  PhotonCountSettings s;
  s.photons = 4000;
  s.batch_photons = 500;
  s.seed = 5;
  const PhotonCountResult a = count_photons(normal_scene(), s);  // default cap
  s.max_collisions = kNever;
  const PhotonCountResult b = count_photons(normal_scene(), s);
  CHECK(a.total("walk_capped") == 0.0);
  CHECK(a.total("walk_capped_photons") == 0.0);
  CHECK(walk_cap_json(a).at("capped_photons").get<uint64_t>() == 0);
  CHECK(walk_cap_warning(a).empty());
  CHECK(a.psi.mean == b.psi.mean);
  CHECK(a.psi.se == b.psi.se);
  CHECK(a.totals_mean == b.totals_mean);
}

TEST_CASE("the deadline ends a walk that never ends by itself", "[photon_count][walk_cap][time]") {
  PhotonCountSettings s;
  s.photons = 8;
  s.batch_photons = 2;
  s.max_collisions = kNever;
  s.time_limit = 0.2;  // seconds; the assertions do not depend on how long it took
  const PhotonCountResult r = count_photons(stiff_scene(), s);
  CHECK(r.time_limit_reached);
  CHECK_FALSE(r.interrupted);
  CHECK(r.photons == 0);  // no walk can finish, so no batch is whole
  CHECK(pct::all_finite(r.psi.mean));
}

TEST_CASE("an interrupt ends a walk that never ends by itself", "[photon_count][walk_cap][interrupt]") {
  PhotonCountSettings s;
  s.photons = 8;
  s.batch_photons = 2;
  s.max_collisions = kNever;
  const PhotonCountResult r = pct::count_interrupted(stiff_scene(), s, 200);
  CHECK(r.interrupted);
  CHECK_FALSE(r.time_limit_reached);
  CHECK(r.photons == 0);
}
