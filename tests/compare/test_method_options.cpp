// Methods that describe themselves (core/method_description.h): a sweep's
// method "options" read strictly by the path tracer's description, recorded
// in the cache key only when they differ from the defaults, and run.
#include <catch2/catch.hpp>

#include <cmath>

#include "compare/executor.h"
#include "compare/plan.h"
#include "compare/sweep.h"
#include "core/util/error.h"
#include "fakes.h"

using namespace bs::cmp;
using nlohmann::json;

namespace {

json pt_sweep(const json& methods) {
  json j = {{"name", "options"}, {"scene", test::small_scene()}, {"kinds", {"image"}}, {"seed", 2}};
  j["methods"] = methods;
  j["reference"] = {{"image", {{"method", "pathtracer"}, {"budget", 8}, {"seed", 1}}}};
  return j;
}

std::string refusal(const json& methods) {
  try {
    parse_sweep(pt_sweep(methods), "t.json", ".", default_registry());
  } catch (const bs::InputError& e) {
    return e.what();
  }
  return "accepted";
}

// Each method row's job key, in row order.
std::vector<std::string> row_keys(const json& methods) {
  const Sweep s = parse_sweep(pt_sweep(methods), "t.json", ".", default_registry());
  std::vector<std::string> out;
  for (const Row& r : make_plan(s, expand(s), default_registry()).rows) out.push_back(r.job_key);
  return out;
}

}  // namespace

TEST_CASE("method options: unknown keys and bad values are refused, naming the field", "[compare][options]") {
  if (!default_registry().find(OutputKind::Image, "pathtracer")) {
    WARN("built without the path tracer");
    return;
  }
  const json depth0 = json::parse(R"([{"name": "pt", "method": "pathtracer", "options": {"max_depth": 0}}])");
  CHECK_THAT(refusal(depth0), Catch::Contains("methods.0.options.max_depth") && Catch::Contains("[1,"));
  const json typo = json::parse(R"([{"name": "pt", "method": "pathtracer", "options": {"max_dept": 4}}])");
  CHECK_THAT(refusal(typo), Catch::Contains("max_dept"));
  const json strat = json::parse(R"([{"name": "pt", "method": "pathtracer", "options": {"strategies": "dist+nope"}}])");
  CHECK_THAT(refusal(strat), Catch::Contains("methods.0.options.strategies") && Catch::Contains("nope"));
  const json guide = json::parse(R"([{"name": "pt", "method": "pathtracer", "options": {"guide_light": "yes"}}])");
  CHECK_THAT(refusal(guide), Catch::Contains("guide_light"));
  const json kind = json::parse(R"([{"name": "pt", "method": "pathtracer", "options": {"max_depth": "4"}}])");
  CHECK_THAT(refusal(kind), Catch::Contains("max_depth"));
  if (default_registry().find(OutputKind::Image, "proposed")) {
    const json none = json::parse(R"([{"name": "proposed", "options": {"max_depth": 4}}])");
    CHECK_THAT(refusal(none), Catch::Contains("takes no options"));
  }
  CHECK(refusal(json::parse(R"([{"name": "pt", "method": "pathtracer", "options": {"max_depth": 3}}])")) == "accepted");
}

TEST_CASE("method options: the defaults keep today's key, other options give other keys", "[compare][options]") {
  if (!default_registry().find(OutputKind::Image, "pathtracer")) {
    WARN("built without the path tracer");
    return;
  }
  const auto plain = row_keys(json::parse(R"([{"name": "pathtracer", "budgets": [2]}])"));
  const auto named = row_keys(json::parse(R"([{"name": "pt", "method": "pathtracer", "budgets": [2]}])"));
  const auto dflt = row_keys(json::parse(
      R"([{"name": "pt", "method": "pathtracer", "budgets": [2], "options": {"max_depth": 1024, "rr_depth": 4}}])"));
  const auto two = row_keys(json::parse(R"([
      {"name": "pt1", "method": "pathtracer", "budgets": [2], "options": {"max_depth": 1}},
      {"name": "pt2", "method": "pathtracer", "budgets": [2], "options": {"max_depth": 2}}])"));
  REQUIRE(plain.size() == 1);
  CHECK(named == plain);  // a row's name is not the method's identity
  CHECK(dflt == plain);   // options equal to the defaults are the default run
  REQUIRE(two.size() == 2);
  CHECK(two[0] != two[1]);
  CHECK(two[0] != plain[0]);
}

// max_depth 1 is single scattering: every higher order adds non-negative
// radiance, so the image sum at depth 8 exceeds depth 1's by the multiple
// scattering of an albedo-0.9 medium, far beyond their standard errors.
TEST_CASE("method options: two max depths run as two estimators", "[compare][options]") {
  if (!default_registry().find(OutputKind::Image, "pathtracer")) {
    WARN("built without the path tracer");
    return;
  }
  const Sweep s = parse_sweep(pt_sweep(json::parse(R"([
      {"name": "pt1", "method": "pathtracer", "budgets": [4], "options": {"max_depth": 1}},
      {"name": "pt8", "method": "pathtracer", "budgets": [4], "options": {"max_depth": 8}}])")),
                              "t.json", ".", default_registry());
  const Plan p = make_plan(s, expand(s), default_registry());
  const Cache cache(test::temp_dir("options"));
  ExecOptions o;
  o.quiet = true;
  o.threads = 2;
  const ExecReport r = run_jobs(p.jobs, default_registry(), cache, o);
  REQUIRE(r.failed == 0);
  REQUIRE(p.rows.size() == 2);
  double sum[2] = {0, 0}, var[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const auto res = cache.load(p.job(p.rows[i].job_key));
    REQUIRE(res);
    const auto& m = res->out.channel("medium");
    const auto& v = res->out.channel("medium.var");
    for (size_t k = 0; k < m.size(); ++k) sum[i] += m[k], var[i] += v[k];
    CHECK(res->out.meta.at("pt.max_depth") == (i == 0 ? "1" : "8"));
  }
  const double z = (sum[1] - sum[0]) / std::sqrt(var[0] + var[1]);
  INFO("depth 1: " << sum[0] << ", depth 8: " << sum[1] << ", z = " << z);
  CHECK(z > 5);
}
