// compare diff: two results tables row by row.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <random>

#include "compare/diff.h"
#include "compare/metrics.h"
#include "fakes.h"
#include "core/util/error.h"
#include "core/util/fileio.h"

using namespace bs;
using namespace bs::cmp;
using nlohmann::json;

namespace {

constexpr double kZ95 = 1.959963984540054;

// A row whose error e has the 95% interval e +- 1.96 se.
json row(const std::string& method, int budget, double albedo, double e, double se, const char* ref = "pt spp=64 seed=1") {
  return {{"kind", "image"},      {"method", method},       {"budget", budget},        {"budget_unit", "steps"},
          {"params", {{"medium.albedo", albedo}}}, {"error", e}, {"error_lo", e - kZ95 * se},
          {"error_hi", e + kZ95 * se}, {"wall_time_s", 0.01}, {"reference", ref},
          {"config_id", "c0-00000000"}};
}

const DiffRow& find(const DiffResult& d, const std::string& method, double albedo) {
  for (const auto& r : d.rows)
    if (r.method == method && r.params.at("medium.albedo").get<double>() == albedo) return r;
  FAIL("row not found");
  return d.rows.front();
}

}  // namespace

TEST_CASE("diff: a change beyond both runs' noise is flagged, one within it is not", "[compare][diff]") {
  json a = {{"rows", json::array()}}, b = {{"rows", json::array()}};
  a["rows"].push_back(row("same", 8, 0.5, 0.30, 0.005));
  b["rows"].push_back(row("same", 8, 0.5, 0.301, 0.005));
  a["rows"].push_back(row("worse", 8, 0.5, 0.30, 0.005));
  b["rows"].push_back(row("worse", 8, 0.5, 0.40, 0.005));
  a["rows"].push_back(row("better", 8, 0.5, 0.30, 0.005));
  b["rows"].push_back(row("better", 8, 0.5, 0.20, 0.005, "pt spp=128 seed=1"));
  a["rows"].push_back(row("gone", 8, 0.5, 0.30, 0.005));
  b["rows"].push_back(row("new", 8, 0.5, 0.30, 0.005));
  json open = row("open", 8, 0.5, 0.30, 0.005);
  open["error_hi"] = nullptr;  // a reference that is mostly noise: no upper bound
  a["rows"].push_back(open);
  b["rows"].push_back(row("open", 8, 0.5, 0.90, 0.005));
  // The same method at another albedo is another row.
  a["rows"].push_back(row("same", 8, 0.8, 0.30, 0.005));
  b["rows"].push_back(row("same", 8, 0.8, 0.30, 0.005));

  const DiffResult d = diff_results(a, b, nullptr, nullptr);
  CHECK(d.rows.size() == 7);
  CHECK(d.compared == 4);
  CHECK(d.z_threshold == Approx(sidak_z(0.05, 4)));
  CHECK(d.worse == 1);
  CHECK(d.better == 1);
  const DiffRow& w = find(d, "worse", 0.5);
  CHECK(w.significant);
  CHECK(w.exceeds_noise);
  CHECK(w.z == Approx(0.10 / std::hypot(0.005, 0.005)).epsilon(1e-9));
  CHECK_FALSE(find(d, "same", 0.5).significant);
  CHECK_FALSE(find(d, "same", 0.5).exceeds_noise);
  CHECK_FALSE(find(d, "better", 0.5).same_reference);
  CHECK_FALSE(find(d, "open", 0.5).decided);
  CHECK_FALSE(find(d, "open", 0.5).significant);
  CHECK((find(d, "gone", 0.5).in_a && !find(d, "gone", 0.5).in_b));
  CHECK((find(d, "new", 0.5).in_b && !find(d, "new", 0.5).in_a));
  const std::string t = diff_text(d, "A", "B");
  CHECK(t.find("WORSE") != std::string::npos);
  CHECK(t.find("only in A") != std::string::npos);
  CHECK(t.find("other reference") != std::string::npos);
  const json j = diff_json(d, "A", "B");
  CHECK(j.at("worse") == 1);
  CHECK(j.at("rows").size() == 7);
}

TEST_CASE("diff: two runs of an unchanged method flag nothing at the family-wise rate", "[compare][diff]") {
  // 40 rows, each run's error drawn from N(e, se) with its interval e +- 1.96 se;
  // the chance that any row is flagged must be alpha = 0.05 (Sidak, independent
  // rows). 1000 trials: the count's standard error is sqrt(1000 .05 .95) = 6.9.
  std::mt19937_64 rng(20261221);
  std::normal_distribution<double> g;
  const int trials = 1000, rows = 40;
  int flagged = 0;
  for (int t = 0; t < trials; ++t) {
    json a = {{"rows", json::array()}}, b = {{"rows", json::array()}};
    for (int i = 0; i < rows; ++i) {
      const double e = 0.1 + 0.01 * i, se = 0.002 * (1 + i % 5);
      a["rows"].push_back(row("m", i, 0.5, e + se * g(rng), se));
      b["rows"].push_back(row("m", i, 0.5, e + se * g(rng), se));
    }
    const DiffResult d = diff_results(a, b, nullptr, nullptr);
    REQUIRE(d.compared == static_cast<size_t>(rows));
    flagged += d.worse + d.better > 0;
  }
  CHECK(std::abs(flagged - 0.05 * trials) < 4 * std::sqrt(trials * 0.05 * 0.95));
}

TEST_CASE("diff: bad folders and tables are refused with a message", "[compare][diff]") {
  CHECK_THROWS_AS(diff_results(json::object(), json{{"rows", json::array()}}, nullptr, nullptr), InputError);
  CHECK_THROWS_AS(diff_results(json{{"rows", {{{"kind", "image"}}}}}, json{{"rows", json::array()}}, nullptr, nullptr),
                  InputError);
  json dup = {{"rows", {row("m", 8, 0.5, 0.3, 0.01), row("m", 8, 0.5, 0.3, 0.01)}}};
  CHECK_THROWS_AS(diff_results(dup, dup, nullptr, nullptr), InputError);
  namespace fs = std::filesystem;
  const fs::path dir = test::temp_dir("diff-folders");
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  CHECK_THROWS_AS(diff_folders((dir / "a").string(), (dir / "b").string()), InputError);  // no results.json
  atomic_write_text((dir / "a" / "results.json").string(), "{not json");
  atomic_write_text((dir / "b" / "results.json").string(), json{{"rows", json::array()}}.dump());
  CHECK_THROWS_AS(diff_folders((dir / "a").string(), (dir / "b").string()), InputError);
  atomic_write_text((dir / "a" / "results.json").string(), json{{"rows", {row("m", 8, 0.5, 0.3, 0.01)}}}.dump());
  atomic_write_text((dir / "b" / "results.json").string(), json{{"rows", {row("m", 8, 0.5, 0.5, 0.01)}}}.dump());
  const DiffResult d = diff_folders((dir / "a").string(), (dir / "b").string());
  CHECK(d.worse == 1);
  fs::remove_all(dir);
}
