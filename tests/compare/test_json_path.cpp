// Dotted field paths (compare/json_path.h): one walk for get and set.
#include <catch2/catch.hpp>

#include "compare/json_path.h"

using namespace bs::cmp;
using nlohmann::json;

TEST_CASE("json_path: get walks objects and array indices, null where nothing is", "[compare][json_path]") {
  const json j = json::parse(R"({"narrowbeam": {"steps": 64}, "beams": [{"B_l": 0.01}, {"B_l": 0.02}]})");
  REQUIRE(json_get(j, "narrowbeam.steps"));
  CHECK(*json_get(j, "narrowbeam.steps") == 64);
  CHECK(*json_get(j, "beams.1.B_l") == 0.02);
  CHECK(json_get(j, "beams.2.B_l") == nullptr);
  CHECK(json_get(j, "beams.x") == nullptr);
  CHECK(json_get(j, "narrowbeam.steps.deeper") == nullptr);
  CHECK(json_get(j, "camera") == nullptr);
}

TEST_CASE("json_path: set writes in place, creates objects, refuses a bad walk unchanged", "[compare][json_path]") {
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
