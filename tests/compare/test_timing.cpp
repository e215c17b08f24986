// How compare times a job (executor.cpp): a fast job's first run is an
// untimed warm-up and its time the minimum of repeats; a slow job is timed by
// its one run; the row says which.
#include <catch2/catch.hpp>

#include <fmt/format.h>

#include <filesystem>

#include "compare/executor.h"
#include "compare/collect.h"
#include "fakes.h"

using namespace bs::cmp;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {
json one_method_sweep() {
  nlohmann::json j = {{"name", "timing"}, {"scene", test::small_scene()}, {"seed", 2}, {"kinds", {"image"}}};
  j["methods"] = nlohmann::json::parse(R"(["quick", "slow"])");
  j["reference"] = nlohmann::json::parse(R"({"image": {"method": "pathtracer", "budget": 64, "seed": 1}})");
  return j;
}
}  // namespace

TEST_CASE("timing: fast jobs are the minimum of repeats after a warm-up, slow ones one run", "[compare][timing]") {
  test::FakeSet f;
  f.add("image", {"pathtracer", false, false, 0, 1.0, "1", 0, 0}, "spp", "", 64, {"psi", "narrowbeam"});
  test::FakeConfig quick{"quick", false, true, 0.01, 0, "1", 0, 0};
  quick.base_seconds = 0.01;  // reports 0.01 + 0.001 x call: the warm-up 0.011, the repeats more
  f.add("image", quick, "steps", "", 0, {"psi"});
  f.add("image", {"slow", false, true, 0.01, 0, "1", 0, 0}, "steps", "", 0, {"psi"});
  const std::string dir = test::temp_dir("timing");
  const Cache cache(dir);
  const Sweep s = parse_sweep(one_method_sweep(), "t.json", ".", f.reg);
  const Plan p = make_plan(s, expand(s), f.reg);
  ExecOptions o;
  o.quiet = true;
  run_jobs(p.jobs, f.reg, cache, o);
  // quick: warm-up + repeats until 0.2 s of timed total and at least 5 repeats.
  const int quick_runs = f.m.at("image/quick")->runs;
  CHECK(quick_runs - 1 >= 5);
  CHECK(f.m.at("image/slow")->runs == 1);
  CHECK(f.m.at("image/pathtracer")->runs == 1);
  const json rows = collect(p, cache, dir + "/out", json::object(), false).table.at("rows");
  for (const auto& r : rows) {
    if (r.at("method") == "quick") {
      CHECK(r.at("timing_repeats").get<int>() == quick_runs - 1);
      CHECK(r.at("timing").get<std::string>() == fmt::format("min of {} after a warm-up", quick_runs - 1));
      // The minimum of the timed repeats: the first repeat (call 2) reports the least.
      CHECK(r.at("wall_time_s").get<double>() == Approx(0.012));
    } else {
      CHECK(r.at("timing_repeats").get<int>() == 1);
      CHECK(r.at("timing").get<std::string>() == "single run");
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("timing: a rerun runs nothing, repeats included", "[compare][timing]") {
  // A rerun finds every job in the cache and runs nothing, repeats included.
  auto f = test::make_fakes();
  const std::string dir = test::temp_dir("timing2");
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f->reg);
  const Plan p = make_plan(s, expand(s), f->reg);
  ExecOptions o;
  o.quiet = true;
  run_jobs(p.jobs, f->reg, Cache(dir), o);
  const int first = f->total_runs();
  CHECK(first == static_cast<int>(p.jobs.size()));
  run_jobs(p.jobs, f->reg, Cache(dir), o);
  CHECK(f->total_runs() == first);
  fs::remove_all(dir);
}
