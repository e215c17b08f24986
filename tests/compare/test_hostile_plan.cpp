// Sweep, plan and cache files come from other people (issue 16, items 2, 4
// and 5): names with control characters or slashes, keys outside their
// format, a plan edited under its old key, cache metadata edited by hand.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "compare/cache.h"
#include "compare/executor.h"
#include "core/util/error.h"
#include "core/util/image.h"
#include "fakes.h"

using namespace bs::cmp;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {
std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const bs::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("hostile: names with control characters or path parts are refused at parse time", "[compare][hostile]") {
  auto f = test::make_fakes();
  json j = test::test_sweep();
  j["name"] = "nice\nid > PWNED\n#";
  CHECK_THAT(refusal([&] { parse_sweep(j, "t.json", ".", f->reg); }), Catch::Contains("name"));
  j["name"] = "../../escaped";
  CHECK_THAT(refusal([&] { parse_sweep(j, "t.json", ".", f->reg); }), Catch::Contains("name"));
  j = test::test_sweep();
  j["scene"]["phase"]["type"] = "gaussian\r";
  CHECK_THAT(refusal([&] { expand(parse_sweep(j, "t.json", ".", f->reg)); }), Catch::Contains("control character"));
  j = test::test_sweep();
  j["description"] = "two\nlines are fine in free text";
  CHECK(refusal([&] { parse_sweep(j, "t.json", ".", f->reg); }).empty());
}

TEST_CASE("hostile: plan keys, ids and names outside their format are refused", "[compare][hostile]") {
  auto f = test::make_fakes();
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f->reg);
  const json good = plan_to_json(make_plan(s, expand(s), f->reg));
  CHECK(refusal([&] { plan_from_json(good, "plan.json"); }).empty());
  auto edited = [&](const std::function<void(json&)>& edit) {
    json p = good;
    edit(p);
    return refusal([&] { plan_from_json(p, "plan.json"); });
  };
  CHECK_THAT(edited([](json& p) { p["jobs"][0]["key"] = "../../X"; }), Catch::Contains("job key"));
  CHECK_THAT(edited([](json& p) { p["rows"][0]["job_key"] = "ABCDEF"; }), Catch::Contains("job_key"));
  CHECK_THAT(edited([](json& p) { p["configs"][0]["id"] = "c00-1234\n"; }), Catch::Contains("config id"));
  CHECK_THAT(edited([](json& p) { p["jobs"][0]["method"] = "a/b"; }), Catch::Contains("method name"));
  CHECK_THAT(edited([](json& p) { p["sweep"]["name"] = "x\ny"; }), Catch::Contains("sweep name"));
  CHECK_THAT(edited([](json& p) { p["jobs"][0]["kind"] = "imag"; }), Catch::Contains("kind \"imag\" is not"));
  CHECK_THAT(edited([](json& p) { p["rows"][0]["kind"] = 7; }), Catch::Contains("kind 7 is not"));
  CHECK_THAT(edited([](json& p) { p["references"][0]["kind"] = "../x"; }), Catch::Contains("is not \"image\" or \"psi\""));
}

TEST_CASE("hostile: a job's key covers the OBJ file its method reads, resolved against the job's folder", "[compare][hostile]") {
  // A plan from elsewhere may name a mesh by a relative path: the key check
  // must hash the file the run will read (base_dir/tri.obj), not whatever
  // the path names from the current folder.
  auto f = test::make_fakes();
  const std::string dir = test::temp_dir("hostile-obj");
  {
    std::ofstream o(fs::path(dir) / "tri.obj");
    o << "v 0 0 -20\nv 1 0 -20\nv 0 1 -20\nf 1 2 3\n";
  }
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f->reg);
  Job job = make_plan(s, expand(s), f->reg).jobs.front();
  job.scene["geometry"] = json::array({{{"type", "obj"}, {"file", "tri.obj"}}});
  job.base_dir = dir;
  REQUIRE_FALSE(fs::exists("tri.obj"));  // nothing of that name where the test runs
  const bs::Scene scene = bs::parse_scene(job.scene, "job", job.base_dir);
  job.key = expected_key(job, f->reg, scene);
  const Cache cache((fs::path(dir) / "cache").string());
  const JobOutcome o = run_job(job, f->reg, cache, 1, true);
  INFO(o.error);
  CHECK(o.status == JobStatus::Ran);
  // The same job with another mesh under that name is another key.
  {
    std::ofstream o2(fs::path(dir) / "tri.obj");
    o2 << "v 0 0 -30\nv 1 0 -30\nv 0 1 -30\nf 1 2 3\n";
  }
  CHECK(expected_key(job, f->reg, bs::parse_scene(job.scene, "job", job.base_dir)) != job.key);
  fs::remove_all(dir);
}

TEST_CASE("hostile: run-job recomputes the key from the job's content", "[compare][hostile]") {
  auto f = test::make_fakes();
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f->reg);
  Plan p = make_plan(s, expand(s), f->reg);
  const std::string dir = test::temp_dir("hostile-key");
  const Cache cache(dir);
  Job edited = p.jobs.front();
  edited.scene["medium"]["albedo"] = 0.123;  // the plan's scene edited under its old key
  const JobOutcome o = run_job(edited, f->reg, cache, 1, true);
  CHECK(o.status == JobStatus::Failed);
  CHECK_THAT(o.error, Catch::Contains("does not match the job's content"));
  CHECK(f->total_runs() == 0);
  CHECK_FALSE(fs::exists(cache.path(edited.key)));
  CHECK(run_job(p.jobs.front(), f->reg, cache, 1, true).status == JobStatus::Ran);
  fs::remove_all(dir);
}

TEST_CASE("hostile: cache metadata edited by hand is detected", "[compare][hostile]") {
  auto f = test::make_fakes();
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f->reg);
  const Plan p = make_plan(s, expand(s), f->reg);
  const std::string dir = test::temp_dir("hostile-meta");
  const Cache cache(dir);
  const Job& job = p.jobs.front();
  REQUIRE(run_job(job, f->reg, cache, 1, true).status == JobStatus::Ran);
  REQUIRE(cache.load(job).has_value());
  for (const char* key : {"wall_time_s", "samples_done", "timing_repeats"}) {
    bs::Image img = bs::read_exr(cache.path(job.key));
    img.meta[key] = "0.000001";
    bs::write_exr(cache.path(job.key), img);
    INFO(key);
    CHECK_FALSE(cache.load(job).has_value());  // set aside as .bad, recomputed by the next run
    CHECK(fs::exists(cache.path(job.key) + ".bad"));
    REQUIRE(run_job(job, f->reg, cache, 1, true).status == JobStatus::Ran);
    fs::remove(cache.path(job.key) + ".bad");
  }
  fs::remove_all(dir);
}

TEST_CASE("hostile: budgets past the tools' own limits and oversized inline scenes are refused", "[compare][hostile]") {
  const MethodRegistry& reg = default_registry();
  if (!reg.find(OutputKind::Image, "pathtracer") || !reg.find(OutputKind::Psi, "photon_count") || !reg.find(OutputKind::Image, "single")) return;  // built without the methods
  auto refused = [&](const nlohmann::json& j, const std::string& needle) {
    CHECK_THROWS_WITH(parse_sweep(j, "t.json", ".", reg), Catch::Contains(needle));
  };
  nlohmann::json j = test::test_sweep();
  j["methods"] = nlohmann::json::array({"single"});
  CHECK_NOTHROW(parse_sweep(j, "t.json", ".", reg));
  nlohmann::json a = j;
  a["reference"]["image"]["budget"] = 1000000000000000LL;  // 1e15 spp: pathtracer --spp takes 1e7
  refused(a, "more than pathtracer accepts");
  nlohmann::json b = j;
  b["methods"] = nlohmann::json::parse(R"([{"name": "photon_count", "budgets": [1000000000000]}])");
  refused(b, "more than photon_count accepts");
  nlohmann::json c = j;
  c["reference"]["image"] = {{"budget", 64}, {"target_noise", 0.1}, {"max_budget", 100000000}};
  refused(c, "more than pathtracer accepts");
  nlohmann::json d = j;
  d["scene"]["description"] = std::string((size_t{64} << 20) + 1, 'x');
  refused(d, "inline scene of more than 64 MiB");
}
