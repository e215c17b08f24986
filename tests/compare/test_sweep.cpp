// Sweep parsing and expansion into configurations.
#include <catch2/catch.hpp>

#include <set>

#include "compare/plan.h"
#include "compare/sweep.h"
#include "core/util/error.h"
#include "fakes.h"

using namespace bs::cmp;
using nlohmann::json;

TEST_CASE("sweep: axes expand to their product, last axis fastest, with stable ids", "[compare][sweep]") {
  auto f = test::make_fakes();
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f->reg);
  const auto c = expand(s);
  REQUIRE(c.size() == 4);
  CHECK(c[0].params == json({{"medium.albedo", 0.5}, {"phase.B", 0.02}}));
  CHECK(c[1].params == json({{"medium.albedo", 0.5}, {"phase.B", 0.05}}));
  CHECK(c[2].params == json({{"medium.albedo", 0.9}, {"phase.B", 0.02}}));
  CHECK(c[2].scene.medium.sigma_s == Approx(0.9));
  CHECK(c[0].id.rfind("c00-", 0) == 0);
  CHECK(c[3].id.rfind("c03-", 0) == 0);
  const auto again = expand(parse_sweep(test::test_sweep(), "t.json", ".", f->reg));
  for (size_t i = 0; i < c.size(); ++i) CHECK(again[i].id == c[i].id);
  // Methods without explicit kinds run for every sweep kind they exist for.
  CHECK(s.methods[0].kinds == std::vector<OutputKind>{OutputKind::Image, OutputKind::Psi});
  CHECK(s.methods[3].kinds == std::vector<OutputKind>{OutputKind::Image});  // pathtracer: images only
}

TEST_CASE("sweep: medium axes keep their partner fixed (core's medium-form rule)", "[compare][sweep]") {
  auto f = test::make_fakes();
  json j = test::test_sweep();
  j["axes"] = json::parse(R"([{"field": "medium.sigma_s", "values": [0.2, 0.4]}])");
  j["scene"]["medium"] = {{"sigma_t", 1.0}, {"albedo", 0.5}};  // sigma_a = 0.5
  auto c = expand(parse_sweep(j, "t.json", ".", f->reg));
  REQUIRE(c.size() == 2);
  CHECK(c[0].scene.medium.sigma_a == Approx(0.5));
  CHECK(c[1].scene.medium.sigma_t == Approx(0.9));
  j["axes"] = json::parse(R"([{"field": "medium.albedo", "values": [0.2, 0.8]}])");
  j["scene"]["medium"] = {{"sigma_s", 0.5}, {"sigma_a", 1.5}};  // sigma_t = 2
  c = expand(parse_sweep(j, "t.json", ".", f->reg));
  CHECK(c[0].scene.medium.sigma_t == Approx(2.0));
  CHECK(c[1].scene.medium.sigma_s == Approx(1.6));
}

TEST_CASE("sweep: linked axes vary several fields together", "[compare][sweep]") {
  auto f = test::make_fakes();
  json j = test::test_sweep();
  j["axes"] = json::parse(R"([{"fields": ["phase.B", "beams.0.B_l"], "values": [[0.02, 0.001], [0.05, 0.004]]},
                             {"field": "narrowbeam.m2_variant", "values": ["paper", "fermi-eyges"]}])");
  const auto c = expand(parse_sweep(j, "t.json", ".", f->reg));
  REQUIRE(c.size() == 4);
  CHECK(c[3].scene.beams[0].B_l() == Approx(0.004));
  CHECK(c[3].scene.narrowbeam.m2_variant == bs::M2Variant::FermiEyges);
  CHECK(c[3].params.at("narrowbeam.m2_variant") == "fermi-eyges");
}

TEST_CASE("sweep: bad sweeps are refused before any work", "[compare][sweep]") {
  auto f = test::make_fakes();
  auto refused = [&](json j, const std::string& needle) {
    try {
      const Sweep s = parse_sweep(j, "t.json", ".", f->reg);
      const auto c = expand(s);
      make_plan(s, c, f->reg);
    } catch (const bs::InputError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(needle) != std::string::npos);
      return;
    }
    FAIL("accepted: " << j.dump());
  };
  json j = test::test_sweep();
  j["methods"].push_back("nonexistent");
  refused(j, "nonexistent");
  j = test::test_sweep();
  j["axes"][0]["field"] = "medium.no_such_field";
  refused(j, "no_such_field");
  j = test::test_sweep();
  j["seed"] = 1;  // the references' seed: the pathtracer rows would replay the reference
  refused(j, "independent");
  j = test::test_sweep();
  j["scene"].erase("camera");
  refused(j, "camera");
  j = test::test_sweep();
  j["reference"].erase("psi");
  refused(j, "reference.psi");
  j = test::test_sweep();
  j["reference"]["image"]["method"] = "good";
  refused(j, "Monte Carlo");
  j = test::test_sweep();
  j["bogus"] = 1;
  refused(j, "bogus");
  j = test::test_sweep();
  j["methods"][2]["budgets"]["image"] = json::array({0});
  refused(j, "budgets");
  j = test::test_sweep();
  j["methods"].push_back(j["methods"][0]);  // one name twice: both rows would write one output file
  refused(j, "already the name of methods.0");
}

TEST_CASE("sweep: one name may serve two kinds in two entries, not one kind twice", "[compare][sweep]") {
  auto f = test::make_fakes();
  json j = test::test_sweep();
  j["methods"] = json::parse(R"([{"name": "good", "kinds": ["image"]}, {"name": "good", "kinds": ["psi"]}])");
  const Sweep s = parse_sweep(j, "t.json", ".", f->reg);
  REQUIRE(s.methods.size() == 2);
  const Plan p = make_plan(s, expand(s), f->reg);
  std::set<std::string> files;  // as collect names them: <kind>_<name>_<budget>
  for (const Row& r : p.rows) files.insert(r.config_id + "/" + to_string(r.kind) + "_" + r.method + "_" + std::to_string(r.budget));
  CHECK(files.size() == p.rows.size());
  j["methods"][1]["kinds"] = json::array({"image", "psi"});
  CHECK_THROWS_WITH(parse_sweep(j, "t.json", ".", f->reg), Catch::Contains("'good' is already the name of methods.0 for kind 'image'"));
}

TEST_CASE("sweep: the sweep as run writes the budget a 0 stands for, unless an axis varies it", "[compare][sweep]") {
  auto f = test::make_fakes();
  json j = test::test_sweep();
  j["methods"] = json::array({"stepper"});
  j["set"] = {"narrowbeam.steps=48"};
  const Sweep s = parse_sweep(j, "t.json", ".", f->reg);
  CHECK(s.methods[0].budgets.at(OutputKind::Image) == std::vector<uint64_t>{0});  // what make_plan reads
  CHECK(s.as_run.at("methods")[0].at("budgets").at("image") == json::array({48}));
  j["axes"] = json::parse(R"([{"field": "narrowbeam.steps", "values": [8, 16]}])");
  const Sweep v = parse_sweep(j, "t.json", ".", f->reg);
  CHECK(v.as_run.at("methods")[0].at("budgets").at("image") == json::array({0}));
}
