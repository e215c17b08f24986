#pragma once
// Small helpers shared by the photon_count tests.
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <thread>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/interrupt.h"
#include "core/scene.h"
#include "photon_count/photon_count.h"
#include "support/stats.h"

namespace bs::pc::pct {

// A scene from inline JSON (beam at the origin along +z unless the JSON says otherwise).
inline Scene scene_from(const nlohmann::json& j, const std::vector<std::string>& sets = {}) {
  return parse_scene(j, "test-scene", ".", sets);
}

inline nlohmann::json pencil_beam() {
  return nlohmann::json::array({{{"position", {0, 0, 0}}, {"direction", {0, 0, 1}}, {"B_l", 0}, {"power", 1}}});
}

// The grid of a test scene: z_max and r_max in length units, nz x nr bins.
struct Grid {
  double z_max;
  int nz;
  double r_max;
  int nr;
};

// The tests' usual scene: a unit pencil beam at the origin along +z in a
// homogeneous unbounded medium.
inline Scene pencil_scene(double sigma_t, double albedo, const nlohmann::json& phase, const Grid& g) {
  return scene_from({{"medium", {{"sigma_t", sigma_t}, {"albedo", albedo}}},
                     {"phase", phase},
                     {"beams", pencil_beam()},
                     {"psi", {{"z_max", g.z_max}, {"nz", g.nz}, {"r_max", g.r_max}, {"nr", g.nr}}}});
}

inline bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// count_photons with the interrupt flag raised after `ms` milliseconds (and
// cleared again before returning).
inline PhotonCountResult count_interrupted(const Scene& sc, const PhotonCountSettings& s, int ms) {
  std::thread stopper([ms] {
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    set_interrupted(true);
  });
  PhotonCountResult r = count_photons(sc, s);
  stopper.join();
  set_interrupted(false);
  return r;
}

// Per-element z-test of estimates x (standard errors se) against exact values e,
// at familywise significance 1e-3 (Sidak, support/stats.h); exact where se = 0.
inline void check_z(const std::vector<double>& x, const std::vector<double>& se, const std::vector<double>& e,
                    const char* what) {
  const bs::test::ZTestResult z = bs::test::z_test(x, se, e, {}, 1e-3, 1e-15);
  INFO(what << ": " << z.message);
  CHECK(z.pass);
}

}  // namespace bs::pc::pct
