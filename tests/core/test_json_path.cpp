// Dotted field paths (core/util/json_path.h): one walk for get and set, used by
// --set (apply_override) and by compare.
#include <catch2/catch.hpp>

#include "core/util/json_path.h"

using namespace bs;
using nlohmann::json;

TEST_CASE("json_path: get walks objects and array indices, null where nothing is", "[core][json_path]") {
  const json j = json::parse(R"({"narrowbeam": {"steps": 64}, "beams": [{"B_l": 0.01}, {"B_l": 0.02}]})");
  REQUIRE(json_get(j, "narrowbeam.steps"));
  CHECK(*json_get(j, "narrowbeam.steps") == 64);
  CHECK(*json_get(j, "beams.1.B_l") == 0.02);
  CHECK(json_get(j, "beams.2.B_l") == nullptr);
  CHECK(json_get(j, "beams.x") == nullptr);
  CHECK(json_get(j, "narrowbeam.steps.deeper") == nullptr);
  CHECK(json_get(j, "camera") == nullptr);
}

TEST_CASE("json_path: set writes in place, creates objects, refuses a bad walk unchanged", "[core][json_path]") {
  json j = json::parse(R"({"narrowbeam": {"steps": 64}, "beams": [{"B_l": 0.01}]})");
  CHECK(json_set(j, "narrowbeam.steps", 128));
  CHECK(j["narrowbeam"]["steps"] == 128);
  CHECK(json_set(j, "beams.0.B_l", 0.5));
  CHECK(j["beams"][0]["B_l"] == 0.5);
  CHECK(json_set(j, "psi.nz", 4));
  CHECK(j["psi"] == json({{"nz", 4}}));
  const json before = j;
  CHECK_FALSE(json_set(j, "beams.3.B_l", 1));
  CHECK_FALSE(json_set(j, "narrowbeam.steps.x", 1));
  CHECK(j == before);
}

TEST_CASE("json_path: a refused write names its first bad part and leaves j unchanged", "[core][json_path]") {
  json j = json::parse(R"({"medium": {"sigma_t": 1}, "beams": [{"B_l": 0.01}]})");
  const json before = j;
  const auto fault = [&](const char* path) { return json_set(j, split_path(path), 1); };
  CHECK(fault("beams.1.B_l").kind == JsonPathFault::NoElement);
  CHECK(fault("beams.1.B_l").part == 1);
  CHECK(fault("beams.x").kind == JsonPathFault::NoElement);
  CHECK(fault("medium.sigma_t.x").kind == JsonPathFault::NotContainer);
  CHECK(fault("medium.sigma_t.x").part == 2);
  CHECK(fault("a..b").kind == JsonPathFault::EmptyPart);
  CHECK(fault("a..b").part == 1);
  CHECK(fault("new.deeper.").kind == JsonPathFault::EmptyPart);  // past what exists, still checked
  CHECK(fault("new.deeper.").part == 2);
  CHECK(j == before);
  CHECK_FALSE(json_set(j, split_path("medium.albedo"), 0.5));
  CHECK(j["medium"]["albedo"] == 0.5);
}
