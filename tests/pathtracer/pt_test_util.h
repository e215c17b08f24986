#pragma once
// Shared helpers of the path tracer tests: render a scene in-process and read
// channels back as doubles.
#include <cstdio>
#include <nlohmann/json.hpp>
#include <utility>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/scene.h"
#include "pathtracer/pathtracer_method.h"

namespace bs::ptt {

inline Scene scene_from(const nlohmann::json& j) { return parse_scene(j, "test-scene", BS_SOURCE_DIR); }

// The whole-path MIS scene: source and camera outside a slab, so that every
// technique (camera paths, light tracing, joins) has finite variance; 8x6.
inline Scene mis_slab_scene() {
  using nlohmann::json;
  return scene_from(
      {{"medium", {{"sigma_t", 1.0}, {"albedo", 0.9}, {"slab", {{"z0", -1}, {"z1", 1}}}}},
       {"phase", {{"type", "gaussian"}, {"B", 0.1}}},
       {"beams", json::array({{{"position", {-4, 0, -1.5}}, {"direction", {1, 0, 0.5}}, {"B_l", 0.02}}})},
       {"camera", {{"position", {0, 0, 4}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov_deg", 70}, {"width", 8}, {"height", 6}}}});
}

inline RunResult render(const Scene& s, const pt::PathTracerOptions& o, uint64_t spp, uint64_t seed = 7, int threads = 2,
                        const Image* resume = nullptr) {
  ThreadLimit limit(threads);
  RunSettings rs;
  rs.seed = seed;
  rs.samples = spp;
  rs.quiet = true;
  rs.resume = resume;
  return pt::make_pathtracer_method(o)->run(s, rs);
}

inline std::vector<double> chan(const Image& img, const std::string& name) {
  const auto& c = img.channel(name);
  return {c.begin(), c.end()};
}
inline std::vector<double> se_of(const Image& img, const std::string& name) {
  std::vector<double> v = chan(img, name + ".var");
  for (double& x : v) x = std::sqrt(std::max(0.0, x));
  return v;
}

// The image sum of channel ch and its standard error, as the path tracer
// records them ("pt.image_sum.<ch>": "sum se").
inline std::pair<double, double> image_sum(const Image& img, const std::string& ch) {
  double s = 0, se = 0;
  std::sscanf(img.meta.at("pt.image_sum." + ch).c_str(), "%lf %lf", &s, &se);
  return {s, se};
}

}  // namespace bs::ptt
