#pragma once
// Small helpers shared by the photon_count tests.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/scene.h"
#include "photon_count/photon_count.h"

namespace bs::pc::pct {

// A scene from inline JSON (beam at the origin along +z unless the JSON says otherwise).
inline Scene scene_from(const nlohmann::json& j, const std::vector<std::string>& sets = {}) {
  return parse_scene(j, "test-scene", ".", sets);
}

inline nlohmann::json pencil_beam() {
  return nlohmann::json::array({{{"position", {0, 0, 0}}, {"direction", {0, 0, 1}}, {"B_l", 0}, {"power", 1}}});
}

inline bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace bs::pc::pct
