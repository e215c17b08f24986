// An interrupted sweep resumes without recomputing finished jobs: once with
// the interrupt flag raised in-process, once with a real kill -9 of a child.
#include <catch2/catch.hpp>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "compare/collect.h"
#include "compare/executor.h"
#include "core/util/interrupt.h"
#include "fakes.h"

extern char** environ;

using namespace bs::cmp;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

Plan plan_of(const test::FakeSet& f) {
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f.reg);
  return make_plan(s, expand(s), f.reg);
}

size_t results_in(const std::string& dir) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".exr";
  return n;
}

// Everything of the table except wall times, which differ between runs.
json numbers_of(json table) {
  for (auto& r : table["rows"]) {
    r.erase("wall_time_s");
    r.erase("reference_time_s");
  }
  return table;
}

}  // namespace

TEST_CASE("resume: an interrupted sweep continues where it stopped", "[compare][resume]") {
  const std::string dir = test::temp_dir("resume-flag"), out = test::temp_dir("resume-flag-out");
  // The 3rd run of each Monte Carlo reference fake raises the interrupt, as SIGINT would.
  auto f = test::make_fakes(0, 0.01, 0, 3);
  const Plan p = plan_of(*f);
  ExecOptions o;
  o.quiet = true;
  const ExecReport r1 = run_jobs(p.jobs, f->reg, Cache(dir), o);
  CHECK(r1.interrupted);
  const size_t done = results_in(dir);
  CHECK(done == r1.ran);
  CHECK(done > 0);
  CHECK(done < p.jobs.size());
  // Partial collection shows the finished rows only.
  const CollectReport partial = collect(p, Cache(dir), out, json::object(), true);
  CHECK(partial.missing > 0);
  CHECK(partial.rows + partial.missing == p.rows.size());
  bs::set_interrupted(false);
  auto g = test::make_fakes();
  const ExecReport r2 = run_jobs(p.jobs, g->reg, Cache(dir), o);
  CHECK_FALSE(r2.interrupted);
  CHECK(r2.cached == done);
  CHECK(static_cast<size_t>(g->total_runs()) == p.jobs.size() - done);
  const CollectReport resumed = collect(p, Cache(dir), out, json::object(), false);
  // The same table as an uninterrupted run.
  const std::string dir2 = test::temp_dir("resume-flag-clean");
  auto h = test::make_fakes();
  run_jobs(p.jobs, h->reg, Cache(dir2), o);
  const CollectReport clean = collect(p, Cache(dir2), out, json::object(), false);
  CHECK(numbers_of(resumed.table) == numbers_of(clean.table));
  fs::remove_all(dir);
  fs::remove_all(dir2);
  fs::remove_all(out);
}

// The child of the next test: runs the sweep slowly into $BS_CMP_CHILD_CACHE.
TEST_CASE("resume child: slow sweep", "[.resume-child]") {
  const char* dir = std::getenv("BS_CMP_CHILD_CACHE");
  REQUIRE(dir);
  auto f = test::make_fakes(150);
  ExecOptions o;
  o.quiet = true;
  run_jobs(plan_of(*f).jobs, f->reg, Cache(dir), o);
}

TEST_CASE("resume: a sweep killed with SIGKILL loses only the job it was running", "[compare][resume]") {
  const std::string dir = test::temp_dir("resume-kill");
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  const std::string env_dir = "BS_CMP_CHILD_CACHE=" + dir;
  std::vector<std::string> env_s;
  for (char** e = environ; *e; ++e) env_s.push_back(*e);
  env_s.push_back(env_dir);
  std::vector<char*> envp;
  for (auto& s : env_s) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::string a0 = exe, a1 = "resume child: slow sweep";
  char* argv[] = {a0.data(), a1.data(), nullptr};
  pid_t pid = 0;
  REQUIRE(posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv, envp.data()) == 0);
  // Wait until a few results are stored, then kill the child mid-job.
  const auto t0 = std::chrono::steady_clock::now();
  while (results_in(dir) < 5 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(70));  // inside the next job's 150 ms
  REQUIRE(::kill(pid, SIGKILL) == 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  CHECK(WIFSIGNALED(status));
  const size_t done = results_in(dir);
  REQUIRE(done >= 5);
  auto f = test::make_fakes();
  const Plan p = plan_of(*f);
  REQUIRE(done < p.jobs.size());
  // Every file under a final name is a valid result (atomic writes).
  size_t valid = 0;
  const Cache c(dir);
  for (const auto& j : p.jobs) valid += c.has(j);
  CHECK(valid == done);
  ExecOptions o;
  o.quiet = true;
  const ExecReport r = run_jobs(p.jobs, f->reg, c, o);
  CHECK(r.cached == done);
  CHECK(static_cast<size_t>(f->total_runs()) == p.jobs.size() - done);
  CHECK(results_in(dir) == p.jobs.size());
  fs::remove_all(dir);
}
