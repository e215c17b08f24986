// The results table against the fakes' known answers, and the output folder.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "compare/collect.h"
#include "compare/executor.h"
#include "compare/flip.h"
#include "core/util/error.h"
#include "core/util/fileio.h"
#include "fakes.h"

using namespace bs::cmp;
using nlohmann::json;
namespace fs = std::filesystem;

TEST_CASE("collect: rows carry the known errors of the fakes", "[compare][collect]") {
  const std::string cache = test::temp_dir("collect-cache"), out = test::temp_dir("collect-out");
  auto f = test::make_fakes();
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f->reg);
  const Plan p = make_plan(s, expand(s), f->reg);
  ExecOptions o;
  o.quiet = true;
  o.jobs = 2;  // two jobs at once, each in its own arena
  REQUIRE(run_jobs(p.jobs, f->reg, Cache(cache), o).ran == p.jobs.size());
  const CollectReport c = collect(p, Cache(cache), out, json{{"command", "test"}}, false);
  REQUIRE(c.rows == 40);
  const json& rows = c.table.at("rows");
  int flip_rows = 0;
  for (const auto& r : rows) {
    INFO(r.dump());
    for (const auto& col : result_columns()) CHECK(r.contains(col));
    CHECK(fs::is_regular_file(fs::path(out) / r.at("output").get<std::string>()));
    CHECK(fs::is_regular_file(fs::path(out) / r.at("reference_output").get<std::string>()));
    const double e = r.at("rel_rms").get<double>(), nf = r.at("noise_floor").get<double>();
    // The reference: truth + noise of relative sigma 1/sqrt(budget) per element.
    const double n_ref = r.at("kind") == "image" ? 256 : 4000;
    CHECK(nf == Approx(1 / std::sqrt(n_ref)).epsilon(0.01));  // every element's se / value is the same
    const size_t n = r.at("elements").get<size_t>();
    const double tol = 5 * std::sqrt(2.0 / static_cast<double>(n));  // relative spread of a sum of n squares
    const std::string m = r.at("method");
    if (m == "good" || m == "bad" || m == "stepper") {
      // Deterministic bias b: E rel_rms^2 ~ b^2 + nf^2 (cross term averages out).
      const double b = m == "good" ? 0.01 : m == "bad" ? 0.2 : 0.05;
      CHECK(e * e == Approx(b * b + nf * nf).epsilon(tol * nf * nf / (b * b + nf * nf) + 0.02));
      if (m == "good") CHECK_FALSE(r.at("above_noise").get<bool>());  // 1% under a noise floor of 1.6% .. 6%
      if (m == "bad" && r.at("kind") == "psi") CHECK(r.at("above_noise").get<bool>());  // 20% over 1.6%
      CHECK(r.at("seed").is_null());
    } else {
      // A Monte Carlo method with an independent seed: E rel_rms^2 = mn^2 + nf^2.
      const double mn = r.at("method_noise").get<double>();
      CHECK(mn == Approx(1 / std::sqrt(static_cast<double>(r.at("budget").get<int>()))).epsilon(0.01));
      CHECK(e * e == Approx(mn * mn + nf * nf).epsilon(tol));
      CHECK(r.at("seed") == 2);
    }
    if (r.at("kind") == "psi") CHECK(r.at("region") == "psi bins r >= 0.16 (axis spike excluded: psi_axis_radius 0.1)");
    if (r.at("kind") == "psi") {
      CHECK(r.at("flip").is_null());
    } else {  // the row's FLIP is HDR-FLIP of the two files it names, computed here from them
      const bs::Image xo = bs::read_exr((fs::path(out) / r.at("output").get<std::string>()).string());
      const bs::Image ro = bs::read_exr((fs::path(out) / r.at("reference_output").get<std::string>()).string());
      const auto& xm = xo.channel("medium");
      const auto& rm = ro.channel("medium");
      // The fakes add Gaussian noise, so some images hold negative values, where FLIP is undefined (null).
      const bool defined = std::all_of(xm.begin(), xm.end(), [](float v) { return v >= 0; }) &&
                           std::all_of(rm.begin(), rm.end(), [](float v) { return v >= 0; });
      CHECK(r.at("flip").is_null() == !defined);
      if (defined) {
        ++flip_rows;
        const double fm = flip_hdr(rm.data(), xm.data(), ro.width, ro.height, 1).mean;
        CHECK(r.at("flip").get<double>() == fm);
        CHECK(fm > 0);
        CHECK(fm < 1);
      }
    }
  }
  CHECK(flip_rows > 0);
  // The folder of docs/compare-output.md.
  for (const char* fn : {"sweep.json", "provenance.json", "results.csv", "results.json"})
    CHECK(fs::is_regular_file(fs::path(out) / fn));
  for (const auto& cfg : p.configs) CHECK(fs::is_regular_file(fs::path(out) / "configs" / cfg.id / "scene.json"));
  const std::string csv = bs::read_text_file(c.results_csv);
  const std::string header = csv.substr(0, csv.find('\n'));
  CHECK(header.rfind("config_id,param:medium.albedo,param:phase.B,kind,method,budget,budget_unit,rel_rms", 0) == 0);
  CHECK(static_cast<size_t>(std::count(csv.begin(), csv.end(), '\n')) == 41);
  const json back = json::parse(bs::read_text_file(c.results_json));
  CHECK(back == c.table);
  const bs::Image ref = bs::read_exr((fs::path(out) / rows[0].at("reference_output").get<std::string>()).string());
  CHECK(ref.channel_index("medium.var") >= 0);
  fs::remove_all(cache);
  fs::remove_all(out);
}

TEST_CASE("collect: a missing result fails unless partial", "[compare][collect]") {
  const std::string cache = test::temp_dir("collect-missing"), out = test::temp_dir("collect-missing-out");
  auto f = test::make_fakes();
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f->reg);
  const Plan p = make_plan(s, expand(s), f->reg);
  CHECK_THROWS_AS(collect(p, Cache(cache), out, json::object(), false), bs::InputError);
  const CollectReport c = collect(p, Cache(cache), out, json::object(), true);
  CHECK(c.rows == 0);
  CHECK(c.missing == 40);
  fs::remove_all(cache);
  fs::remove_all(out);
}

TEST_CASE("collect: jobs run one by one from a plan file give the local run's table", "[compare][collect]") {
  const std::string c1 = test::temp_dir("plan-local"), c2 = test::temp_dir("plan-jobs"), out = test::temp_dir("plan-out");
  auto f = test::make_fakes();
  const Sweep s = parse_sweep(test::test_sweep(), "t.json", ".", f->reg);
  const Plan p = make_plan(s, expand(s), f->reg);
  ExecOptions o;
  o.quiet = true;
  run_jobs(p.jobs, f->reg, Cache(c1), o);
  const json local = collect(p, Cache(c1), out, json::object(), false).table;
  // What `compare plan` writes and `compare run-job PLAN --index i` reads, in reverse order.
  const Plan q = plan_from_json(json::parse(plan_to_json(p).dump()), "plan.json");
  auto g = test::make_fakes();
  for (size_t i = q.jobs.size(); i-- > 0;) CHECK(run_job(q.jobs[i], g->reg, Cache(c2), 1, true).status == JobStatus::Ran);
  CHECK(run_job(q.jobs[0], g->reg, Cache(c2), 1, true).status == JobStatus::Cached);
  json jobs = collect(q, Cache(c2), out, json::object(), false).table;
  json loc = local;
  for (json* t : {&jobs, &loc})
    for (auto& r : (*t)["rows"]) {
      r.erase("wall_time_s");  // the fakes report their call count as time
      r.erase("reference_time_s");
    }
  CHECK(jobs == loc);
  for (const auto& d : {c1, c2, out}) fs::remove_all(d);
}
