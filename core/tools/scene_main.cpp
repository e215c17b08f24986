// bs_scene: validates a scene file and prints what every method would read.
//   bs_scene SCENE.json [--set key=value ...] [--scene-only]
// stdout: {"scene": <effective scene>, "derived": <derived values>} (or, with
// --scene-only, just the effective scene, re-loadable as a scene file).
// Bad input (scene or command line): one line on stderr, exit 2.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>

#include "core/cli.h"
#include "core/util/error.h"
#include "core/scene/scene.h"

namespace {

using nlohmann::json;

// Scene::derived() plus values a person checking a scene wants to see:
// angular spreads in degrees and the grid spacing.
json derived_values(const bs::Scene& s) {
  json d = s.derived();
  const double deg = 180.0 / bs::kPi;
  d["phase_mean_theta2"] = s.phase->mean_theta2();
  d["phase_rms_angle_deg"] = std::sqrt(s.phase->mean_theta2()) * deg;
  json beams = json::array();
  for (const auto& b : s.beams) {
    json e = {{"position", {b.position().x, b.position().y, b.position().z}},
              {"direction", {b.direction().x, b.direction().y, b.direction().z}},
              {"B_l", b.B_l()},
              {"power", b.power()},
              {"pencil", b.is_delta()}};
    if (const bs::GaussianLobe* l = b.lobe()) {
      e["mean_cosine"] = l->mean_cosine();
      e["rms_angle_deg"] = std::sqrt(l->mean_theta2()) * deg;
    }
    beams.push_back(e);
  }
  d["beams"] = beams;
  d["psi"] = {{"dz", s.psi.dz()}, {"dr", s.psi.dr()}, {"bins", static_cast<long long>(s.psi.nz) * s.psi.nr}};
  if (s.camera) d["camera"] = {{"pixel_area", s.camera->pixel_area()}};
  d["shapes"] = s.shapes.size();
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bs_scene: validate a beamshaft scene and print the effective scene and derived values"};
  std::string path;
  std::vector<std::string> sets;
  bool scene_only = false;
  app.add_option("scene", path, "Scene file (JSON, docs/scene-format.md)")->required();
  app.add_option("--set", sets, "Override a scene field: --set medium.albedo=0.8 (repeatable)");
  app.add_flag("--scene-only", scene_only, "Print only the effective scene (a re-loadable scene file)");
  if (const int rc = bs::parse_cli(app, argc, argv, "bs_scene"); rc >= 0) return rc;
  return bs::run_tool("bs_scene", [&] {
    const bs::Scene s = bs::load_scene(path, sets);
    const json out = scene_only ? s.effective : json{{"scene", s.effective}, {"derived", derived_values(s)}};
    fmt::print("{}\n", out.dump(2));
    return 0;
  });
}
