#pragma once
// Shared helpers of the path tracer tests: render a scene in-process, read
// channels back as doubles, and check two images' agreement.
#include <catch2/catch.hpp>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <utility>
#include <string>
#include <vector>

#include "core/util/parallel.h"
#include "core/scene/scene.h"
#include "pathtracer/pathtracer_method.h"
#include "support/stats.h"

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

// Options for agreement tests on mis_slab_scene: Russian roulette from the
// first event (the shares tested where the path sets differ most), no guiding.
inline pt::PathTracerOptions agreement_options(const std::string& strategies) {
  pt::PathTracerOptions o;
  pt::set_strategies(o, strategies);
  o.rr_depth = 1;
  o.guide_light = pt::PathTracerOptions::Guiding::Off;
  o.guide_camera = pt::PathTracerOptions::Guiding::Off;
  return o;
}

// Channel ch of img agrees with ref's: per pixel (z-test on the stored
// variances, Sidak-corrected over the pixels) and on the image sum with its
// own standard error (film.h).
inline void check_agreement(const Image& ref, const Image& img, const std::string& ch, const std::string& what) {
  const auto z = bs::test::z_test(chan(img, ch), se_of(img, ch), chan(ref, ch), se_of(ref, ch), 1e-3, 1e-20);
  INFO(what << " [" << ch << "] per pixel: " << z.message);
  CHECK(z.pass);
  CHECK(z.tested > 40);
  const auto [a, sa] = image_sum(img, ch);
  const auto [b, sb] = image_sum(ref, ch);
  const auto zs = bs::test::z_test({a}, {sa}, {b}, {sb}, 1e-3);
  INFO(what << " [" << ch << "] image sum " << a << " +- " << sa << " vs " << b << " +- " << sb << ": " << zs.message);
  CHECK(zs.pass);
  CHECK(sa > 0);
}

}  // namespace bs::ptt
