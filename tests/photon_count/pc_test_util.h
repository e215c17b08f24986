#pragma once
// Small helpers shared by the photon_count tests.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/util/fileio.h"
#include "core/util/interrupt.h"
#include "core/scene/scene.h"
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

// What the command-line tests share: a folder of their own under the build's
// test_tmp with the scene written into it, and the photon_count of this build.
struct ToolFolder {
  std::filesystem::path dir;
  std::string scene;  // dir/scene.json
  std::string exe;    // the photon_count binary
  std::string file(const std::string& name) const { return (dir / name).string(); }
};

inline ToolFolder tool_folder(const std::string& name, const nlohmann::json& scene) {
  ToolFolder t;
  t.dir = std::filesystem::path(BS_BINARY_DIR) / "test_tmp" / name;
  std::filesystem::create_directories(t.dir);
  t.scene = t.file("scene.json");
  atomic_write_text(t.scene, scene.dump());
  t.exe = std::string(BS_BINARY_DIR) + "/photon_count/photon_count";
  REQUIRE(std::filesystem::exists(t.exe));
  return t;
}

// Runs cmd through the shell: its exit status, -1 if it did not exit.
inline int run_shell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace bs::pc::pct
