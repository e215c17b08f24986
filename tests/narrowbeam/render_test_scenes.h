#pragma once
// Small scenes shared by the renderer tests (tests/narrowbeam/test_render*.cpp).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "core/scene/scene.h"

namespace bs::nb::test {

// The paper-like beam seen from the side (scenes/paper_like.json) at a small resolution.
inline nlohmann::json side_scene(int w = 24, int h = 18) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "medium": {"sigma_t": 1.0, "albedo": 0.95},
    "phase": {"type": "gaussian", "B": 0.05},
    "beams": [{"position": [-4, 0, 0], "direction": [1, 0, 0], "B_l": 0.005, "power": 1.0}],
    "camera": {"position": [0, 0, 8], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_deg": 60, "width": 24, "height": 18}
  })");
  j["camera"]["width"] = w;
  j["camera"]["height"] = h;
  return j;
}

inline Scene make(const nlohmann::json& j, const std::vector<std::string>& sets = {}) {
  return parse_scene(j, "test-scene", ".", sets);
}

inline RunSettings quiet(uint64_t samples = 0) {
  RunSettings s;
  s.quiet = true;
  s.samples = samples;
  return s;
}

}  // namespace bs::nb::test
