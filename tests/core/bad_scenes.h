#pragma once
// The catalogue of bad scene input shared by the parser tests and the
// bs_scene tool tests: each entry is a scene text (or a mutation of the
// example scene) and the field path its message must name.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace bs::test {

struct BadScene {
  std::string label;
  std::string text;   // the scene file's content
  std::string field;  // field path the message must contain ("" for malformed JSON)
  std::vector<std::string> sets;  // --set overrides applied on load
};

// The example scene scenes/paper_like.json as JSON.
nlohmann::json example_scene();
std::vector<BadScene> bad_scenes();

}  // namespace bs::test
