// The result cache: what changes is recomputed, what does not is not.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <set>

#include "compare/executor.h"
#include "compare/plan.h"
#include "fakes.h"

using namespace bs::cmp;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

Plan plan_of(const json& sj, const test::FakeSet& f) {
  const Sweep s = parse_sweep(sj, "t.json", ".", f.reg);
  return make_plan(s, expand(s), f.reg);
}

ExecReport run_all(const json& sj, const test::FakeSet& f, const std::string& cache) {
  ExecOptions o;
  o.quiet = true;
  return run_jobs(plan_of(sj, f).jobs, f.reg, Cache(cache), o);
}

int runs(const test::FakeSet& f, const std::string& kind) {
  int n = 0;
  for (const auto& [k, m] : f.m)
    if (k.rfind(kind + "/", 0) == 0) n += m->runs;
  return n;
}

}  // namespace

TEST_CASE("cache: a rerun of an unchanged sweep computes nothing", "[compare][cache]") {
  const std::string dir = test::temp_dir("cache-same");
  auto f = test::make_fakes();
  // 4 configurations x (2 references + 6 image + 4 psi method runs)
  ExecReport r = run_all(test::test_sweep(), *f, dir);
  CHECK(r.ran == 48);
  CHECK(f->total_runs() == 48);
  auto g = test::make_fakes();  // a new process, as it were
  r = run_all(test::test_sweep(), *g, dir);
  CHECK(r.cached == 48);
  CHECK(r.ran == 0);
  CHECK(g->total_runs() == 0);
  fs::remove_all(dir);
}

TEST_CASE("cache: a changed scene field recomputes exactly the jobs that read it", "[compare][cache]") {
  const std::string dir = test::temp_dir("cache-changed");
  auto f = test::make_fakes();
  run_all(test::test_sweep(), *f, dir);
  // The camera is read by image methods only.
  json j = test::test_sweep();
  j["set"] = {"camera.width=14"};
  auto g = test::make_fakes();
  ExecReport r = run_all(j, *g, dir);
  CHECK(runs(*g, "image") == 4 * 7);
  CHECK(runs(*g, "psi") == 0);
  CHECK(r.cached == 4 * 5);
  // A new albedo value: only the two configurations that have it.
  j = test::test_sweep();
  j["axes"][0]["values"] = {0.5, 0.8};
  auto h = test::make_fakes();
  r = run_all(j, *h, dir);
  CHECK(h->total_runs() == 2 * 12);
  CHECK(r.cached == 2 * 12);
  // Widening the sweep by a value computes only the new configurations.
  j["axes"][0]["values"] = {0.5, 0.8, 0.9};
  auto k = test::make_fakes();
  r = run_all(j, *k, dir);
  CHECK(k->total_runs() == 0);
  CHECK(r.cached == 6 * 12);
  fs::remove_all(dir);
}

TEST_CASE("cache: keys follow method versions and seeds, not what does not matter", "[compare][cache]") {
  auto f = test::make_fakes();
  const Plan a = plan_of(test::test_sweep(), *f);
  auto keys_of = [](const Plan& p, const std::string& method, const std::string& role) {
    std::set<std::string> k;
    for (const auto& j : p.jobs)
      if (j.method == method && to_string(j.role) == role) k.insert(j.key);
    return k;
  };
  // A new version of "good" changes its keys only.
  auto g = test::make_fakes();
  g->reg.add({OutputKind::Image, "good", "steps", "", 0, {"psi"}, [] {
                return std::make_shared<test::FakeMethod>(test::FakeConfig{"good", false, true, 0.01, 0, "2"});
              }, 0, nullptr, nullptr});
  const Plan b = plan_of(test::test_sweep(), *g);
  CHECK(keys_of(a, "good", "method") != keys_of(b, "good", "method"));
  CHECK(keys_of(a, "bad", "method") == keys_of(b, "bad", "method"));
  CHECK(keys_of(a, "pathtracer", "reference") == keys_of(b, "pathtracer", "reference"));
  // Another method seed: the Monte Carlo method runs change, deterministic ones and references do not.
  json j = test::test_sweep();
  j["seed"] = 3;
  const Plan c = plan_of(j, *f);
  CHECK(keys_of(a, "pathtracer", "method") != keys_of(c, "pathtracer", "method"));
  CHECK(keys_of(a, "good", "method") == keys_of(c, "good", "method"));
  CHECK(keys_of(a, "pathtracer", "reference") == keys_of(c, "pathtracer", "reference"));
  // The scene's name is not part of any key.
  j = test::test_sweep();
  j["scene"]["name"] = "renamed";
  const Plan d = plan_of(j, *f);
  for (size_t i = 0; i < a.jobs.size(); ++i) CHECK(a.jobs[i].key == d.jobs[i].key);
  // Every key is distinct within a plan, and plans survive JSON.
  std::set<std::string> all;
  for (const auto& jb : a.jobs) all.insert(jb.key);
  CHECK(all.size() == a.jobs.size());
  const Plan e = plan_from_json(plan_to_json(a), "plan.json");
  REQUIRE(e.jobs.size() == a.jobs.size());
  CHECK(e.jobs[5].key == a.jobs[5].key);
  CHECK(e.jobs[5].scene == a.jobs[5].scene);
  CHECK(e.rows.size() == a.rows.size());
}

TEST_CASE("cache: a budget given as a scene field goes into the job's scene", "[compare][cache]") {
  auto f = test::make_fakes();
  json j = test::test_sweep();
  j["methods"] = json::parse(R"([{"name": "stepper", "kinds": ["image"], "budgets": [8, 32]},
                                 {"name": "stepper", "kinds": ["psi"]}])");
  const Plan p = plan_of(j, *f);
  std::vector<uint64_t> steps, axis;
  for (const auto& jb : p.jobs) {
    if (jb.method != "stepper") continue;
    CHECK(jb.samples == 0);
    if (jb.kind == OutputKind::Image) {
      CHECK(jb.scene.at("narrowbeam").at("steps").get<uint64_t>() == jb.budget);
      steps.push_back(jb.budget);
    } else {
      axis.push_back(jb.budget);
    }
  }
  CHECK(steps == std::vector<uint64_t>{8, 32, 8, 32, 8, 32, 8, 32});
  CHECK(axis == std::vector<uint64_t>(4, 4096));  // the scene's default narrowbeam.axis_samples
}

TEST_CASE("cache: a corrupt or foreign file is never taken as a result", "[compare][cache]") {
  const std::string dir = test::temp_dir("cache-corrupt");
  auto f = test::make_fakes();
  const Plan p = plan_of(test::test_sweep(), *f);
  run_all(test::test_sweep(), *f, dir);
  const Cache c(dir);
  // Truncate one result, and put another key's file under a second name.
  const std::string p0 = c.path(p.jobs[0].key), p1 = c.path(p.jobs[1].key);
  const auto size = fs::file_size(p0);
  fs::resize_file(p0, size / 2);
  fs::copy_file(c.path(p.jobs[2].key), p1, fs::copy_options::overwrite_existing);
  CHECK_FALSE(c.has(p.jobs[0]));
  CHECK(fs::exists(p0 + ".bad"));
  auto g = test::make_fakes();
  const ExecReport r = run_all(test::test_sweep(), *g, dir);
  CHECK(r.ran == 2);  // the truncated file and the impostor, nothing else
  CHECK(fs::exists(p1 + ".bad"));
  CHECK(c.has(p.jobs[0]));
  CHECK(c.has(p.jobs[1]));
  fs::remove_all(dir);
}

TEST_CASE("cache: a target-noise reference runs a pilot, then the budget that reaches the target", "[compare][cache]") {
  const std::string dir = test::temp_dir("cache-target");
  auto f = test::make_fakes();
  json j = test::test_sweep();
  j["axes"] = json::parse(R"([{"field": "medium.albedo", "values": [0.9]}])");
  j["methods"] = json::array({"good"});
  // The fake's noise floor at budget b is about 1/sqrt(b): the pilot at 16 gives 0.25, so images need
  // 16 (0.25 / 0.025)^2 = 1600, planned 10% over in multiples of 16; Psi at most its cap of 2000.
  j["reference"]["image"] = {{"budget", 16}, {"target_noise", 0.025}, {"max_budget", 100000}};
  j["reference"]["psi"] = {{"budget", 16}, {"target_noise", 0.025}, {"max_budget", 2000}};
  const Sweep s = parse_sweep(j, "t.json", ".", f->reg);
  CHECK(make_plan(s, expand(s), f->reg).pending_references == 2);
  ExecOptions o;
  o.quiet = true;
  const SweepRun r = run_sweep(s, f->reg, Cache(dir), o);
  CHECK(r.plan.pending_references == 0);
  REQUIRE(r.plan.rows.size() == 2);
  uint64_t spp = 0;
  REQUIRE(std::sscanf(r.plan.rows[0].reference.c_str(), "pathtracer spp=%lu seed=1", &spp) == 1);
  CHECK(spp % 16 == 0);
  CHECK(spp >= 1600);
  CHECK(spp <= 1900);
  uint64_t photons = 0;
  REQUIRE(std::sscanf(r.plan.rows[1].reference.c_str(), "photon_count photons=%lu seed=1", &photons) == 1);
  CHECK(photons % 16 == 0);
  CHECK(photons <= 2000);
  CHECK(r.exec.ran == 6);  // 2 pilots, 2 references, 2 method runs
  CHECK(f->m.at("image/pathtracer")->runs == 2);
  auto g = test::make_fakes();
  CHECK(run_sweep(s, g->reg, Cache(dir), o).exec.ran == 0);
  CHECK(g->total_runs() == 0);
  fs::remove_all(dir);
}

TEST_CASE("cache: a result with an empty metadata value loads back (EXR does not store empty attributes)",
          "[compare][cache]") {
  const std::string dir = test::temp_dir("cache-empty-meta");
  auto f = test::make_fakes();
  const Plan p = plan_of(test::test_sweep(), *f);
  const Cache c(dir);
  bs::RunResult r;
  r.out = bs::Image(12, 8);
  r.out.add_channel("medium");
  r.out.add_channel("medium.var");
  r.out.meta["axis_warning"] = "";
  r.samples_done = 1;
  const Job* image_job = nullptr;
  for (const auto& j : p.jobs)
    if (j.kind == OutputKind::Image && !image_job) image_job = &j;
  REQUIRE(image_job);
  c.store(*image_job, r);
  CHECK(c.has(*image_job));
  CHECK_FALSE(fs::exists(c.path(image_job->key) + ".bad"));
  fs::remove_all(dir);
}
