// References in chunks (compare/reference_chunks.h): the merge by hand, the
// plan's chunk count from a target noise with the fakes (known noise), and
// the merge of real path-tracer chunks against one run of the same total
// budget and against the chunks' own scatter.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <set>

#include "compare/collect.h"
#include "compare/executor.h"
#include "compare/reference_chunks.h"
#include "core/util/error.h"
#include "fakes.h"
#include "support/stats.h"

using namespace bs::cmp;
using bs::Image;
using bs::InputError;
namespace st = bs::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

Image chunk_image(float value, float var, const std::string& seed) {
  Image im(2, 1);
  im.add_channel("medium") = {value, 2 * value};
  im.add_channel("medium.var") = {var, 2 * var};
  im.add_channel("pt.state.s1.0") = {1, 2};  // no .var partner: not merged
  im.meta["seed"] = seed;
  im.meta["variance_dof"] = "15";
  im.meta["scene"] = "{}";
  im.meta["pt.image_sum.medium"] = "3 0.1";
  return im;
}

ExecOptions quiet() {
  ExecOptions o;
  o.quiet = true;
  return o;
}

}  // namespace

TEST_CASE("chunks: the merge weights means by samples and variances by their square", "[compare][chunks]") {
  const Image a = chunk_image(1.0f, 0.04f, "1"), b = chunk_image(4.0f, 0.01f, "99");
  const Image m = merge_chunks({{&a, 10, "ka"}, {&b, 30, "kb"}});
  // mean = (10 * 1 + 30 * 4) / 40, var = (1/4)^2 0.04 + (3/4)^2 0.01.
  CHECK(m.channel("medium")[0] == Approx(3.25));
  CHECK(m.channel("medium")[1] == Approx(6.5));
  CHECK(m.channel("medium.var")[0] == Approx(0.0025 + 0.005625));
  CHECK(m.channel_index("pt.state.s1.0") < 0);
  CHECK(m.meta.at("samples") == "40");
  CHECK(m.meta.at("variance_dof") == "30");
  CHECK(m.meta.at("reference_chunks") == "2");
  CHECK(m.meta.at("reference_chunk_keys") == "ka kb");
  CHECK(m.meta.at("reference_chunk_seeds") == "1 99");
  CHECK(m.meta.count("pt.image_sum.medium") == 0);  // a per-run figure, not the merge's
  CHECK(m.meta.at("scene") == "{}");
  Image other(3, 1);
  other.add_channel("medium");
  other.add_channel("medium.var");
  CHECK_THROWS(merge_chunks({{&a, 10, "ka"}, {&other, 10, "ko"}}));
  CHECK_THROWS(merge_chunks({{&a, 0, "ka"}}));
}

TEST_CASE("chunks: seeds of chunks are distinct, 62-bit, and chunk 0 keeps the reference's seed", "[compare][chunks]") {
  std::set<uint64_t> seen;
  for (uint64_t k = 0; k < 10000; ++k) {
    const uint64_t s = chunk_seed(1, k);
    CHECK(s < (uint64_t{1} << 62));
    seen.insert(s);
  }
  CHECK(seen.size() == 10000);
  CHECK(chunk_seed(1, 0) == 1);
  CHECK(chunk_seed(7, 0) == 7);
}

TEST_CASE("chunks: a target noise picks the chunk count, and a lower target only adds chunks", "[compare][chunks]") {
  const std::string dir = test::temp_dir("chunks-target");
  auto f = test::make_fakes();
  json j = test::test_sweep();
  j["axes"] = json::parse(R"([{"field": "medium.albedo", "values": [0.9]}])");
  j["kinds"] = {"image"};
  j["methods"] = json::array({"good"});
  // The fake's floor at budget b is 1/sqrt(b): one chunk of 16 gives 0.25, so
  // 0.05 needs 1.1 x 25 = 27.5 -> 28 chunks, planned from the pilot chunk.
  j["reference"] = {{"image", {{"method", "pathtracer"}, {"budget", 16}, {"seed", 1}, {"target_noise", 0.05},
                               {"max_chunks", 100}}}};
  const Sweep s = parse_sweep(j, "t.json", ".", f->reg);
  const Cache cache(dir);
  const SweepRun r = run_sweep(s, f->reg, cache, quiet());
  REQUIRE(r.plan.rows.size() == 1);
  const auto keys = r.plan.rows[0].reference_keys();
  CHECK(keys.size() >= 26);
  CHECK(keys.size() <= 30);
  CHECK(f->m.at("image/pathtracer")->runs == static_cast<int>(keys.size()));
  // Chunk 0 is the reference a sweep without chunks runs.
  json single = j;
  single["reference"]["image"] = {{"method", "pathtracer"}, {"budget", 16}, {"seed", 1}};
  const Sweep s1 = parse_sweep(single, "t.json", ".", f->reg);
  CHECK(make_plan(s1, expand(s1), f->reg).rows[0].ref_key == keys.front());
  // The merge reaches the target, and the row scores against it from the cache alone.
  const auto ref = load_reference(r.plan, cache, keys);
  REQUIRE(ref);
  const std::string out = dir + "/out";
  const CollectReport cr = collect(r.plan, cache, out, json::object(), false);
  REQUIRE(cr.rows == 1);
  const json row = cr.table.at("rows")[0];
  CHECK(row.at("noise_floor").get<double>() <= 0.05);
  CHECK(row.at("reference").get<std::string>().find(std::to_string(keys.size()) + " chunks of spp=16") != std::string::npos);
  CHECK(row.at("reference_time_s").get<double>() == Approx(static_cast<double>(keys.size())).epsilon(0.05));  // the chunks' runs, summed
  const Image written = bs::read_exr(out + "/" + row.at("reference_output").get<std::string>());
  CHECK(written.meta.at("reference_chunks") == std::to_string(keys.size()));
  CHECK(written.meta.at("samples") == std::to_string(16 * keys.size()));
  // A lower target extends the same reference: only new chunks run.
  json lower = j;
  lower["reference"]["image"]["target_noise"] = 0.03;
  auto g = test::make_fakes();
  const Sweep s2 = parse_sweep(lower, "t.json", ".", g->reg);
  const SweepRun r2 = run_sweep(s2, g->reg, cache, quiet());
  REQUIRE(r2.plan.rows.size() == 1);
  const auto keys2 = r2.plan.rows[0].reference_keys();
  CHECK(keys2.size() > keys.size());
  CHECK(std::equal(keys.begin(), keys.end(), keys2.begin()));
  CHECK(g->m.at("image/pathtracer")->runs == static_cast<int>(keys2.size() - keys.size()));
  CHECK(g->m.at("image/good")->runs == 0);  // the method row is not recomputed
  // The cap is honoured.
  json capped = j;
  capped["reference"]["image"]["target_noise"] = 0.001;
  capped["reference"]["image"]["max_chunks"] = 40;
  auto h = test::make_fakes();
  const SweepRun r3 = run_sweep(parse_sweep(capped, "t.json", ".", h->reg), h->reg, cache, quiet());
  REQUIRE(r3.plan.rows.size() == 1);
  CHECK(r3.plan.rows[0].reference_keys().size() == 40);
  // The plan's JSON carries the chunk lists; one naming a job the plan lacks is refused.
  json pj = plan_to_json(r2.plan);
  CHECK(plan_from_json(pj, "p.json").rows[0].reference_keys() == keys2);
  pj["rows"][0]["ref_keys"][1] = std::string(32, 'a');
  CHECK_THROWS_AS(plan_from_json(pj, "p.json"), InputError);
  fs::remove_all(dir);
}

TEST_CASE("chunks: bad chunk settings are refused", "[compare][chunks]") {
  auto f = test::make_fakes();
  auto refused = [&](const json& ref) {
    json j = test::test_sweep();
    j["reference"]["image"] = ref;
    CHECK_THROWS_AS(parse_sweep(j, "t.json", ".", f->reg), InputError);
  };
  refused({{"budget", 16}, {"max_chunks", 10}});                                           // no target
  refused({{"budget", 16}, {"target_noise", 0.1}, {"max_chunks", 10}, {"max_budget", 100}});  // both caps
  refused({{"budget", 16}, {"target_noise", 0.1}, {"chunks", 4}, {"max_chunks", 10}});
  refused({{"budget", 16}, {"chunks", 0}});
  refused({{"budget", 16}, {"chunks", 1000001}});
}

TEST_CASE("chunks: a references-only sweep makes and writes its references", "[compare][chunks]") {
  const std::string dir = test::temp_dir("chunks-only");
  auto f = test::make_fakes();
  json j = test::test_sweep();
  j["methods"] = json::array();
  j["kinds"] = {"image"};
  j["reference"] = {{"image", {{"method", "pathtracer"}, {"budget", 16}, {"seed", 1}, {"chunks", 3}}}};
  const Sweep s = parse_sweep(j, "t.json", ".", f->reg);
  const Cache cache(dir);
  const SweepRun r = run_sweep(s, f->reg, cache, quiet());
  CHECK(r.plan.rows.empty());
  REQUIRE(r.plan.references.size() == 4);  // one per configuration
  CHECK(f->m.at("image/pathtracer")->runs == 12);
  const CollectReport cr = collect(r.plan, cache, dir + "/out", json::object(), false);
  CHECK(cr.references == 4);
  CHECK(fs::exists(dir + "/out/configs/" + r.plan.references[0].config_id + "/image_reference.exr"));
  j.erase("reference");
  CHECK_THROWS_AS(parse_sweep(j, "t.json", ".", f->reg), InputError);  // neither methods nor references
  fs::remove_all(dir);
}

// The real path tracer: K chunks of n spp against one run of K n spp (another
// seed) pixel by pixel (z-test, Sidak over pixels), and the merged variance
// against the chunks' scatter (chi-square over pixels).
TEST_CASE("chunks: merged path-tracer chunks match one run of the total budget and their own scatter",
          "[compare][chunks]") {
  const std::string dir = test::temp_dir("chunks-pt");
  const MethodRegistry& reg = default_registry();
  json scene = test::small_scene();
  scene["medium"]["sigma_t"] = 0.5;
  const int k_chunks = 8, n = 16;
  auto sweep = [&](const json& ref) {
    json j = {{"name", "chunks"}, {"scene", scene}, {"kinds", {"image"}}, {"methods", json::array()}};
    j["reference"] = {{"image", ref}};
    return parse_sweep(j, "t.json", ".", reg);
  };
  const Cache cache(dir);
  const SweepRun chunked = run_sweep(sweep({{"method", "pathtracer"}, {"budget", n}, {"seed", 1}, {"chunks", k_chunks}}),
                                     reg, cache, quiet());
  const SweepRun whole = run_sweep(sweep({{"method", "pathtracer"}, {"budget", n * k_chunks}, {"seed", 5}}), reg, cache,
                                   quiet());
  REQUIRE(chunked.plan.references.size() == 1);
  const auto& keys = chunked.plan.references[0].keys;
  REQUIRE(keys.size() == static_cast<size_t>(k_chunks));
  const auto merged = load_reference(chunked.plan, cache, keys);
  const auto one = load_reference(whole.plan, cache, whole.plan.references[0].keys);
  REQUIRE(merged);
  REQUIRE(one);
  CHECK(merged->out.meta.at("variance_dof") == std::to_string(k_chunks * (n - 1)));
  const auto& mm = merged->out.channel("medium");
  const auto& mv = merged->out.channel("medium.var");
  const auto& om = one->out.channel("medium");
  const auto& ov = one->out.channel("medium.var");
  std::vector<double> x, sx, e, se;
  for (size_t p = 0; p < mm.size(); ++p) {
    x.push_back(mm[p]);
    sx.push_back(std::sqrt(static_cast<double>(mv[p])));
    e.push_back(om[p]);
    se.push_back(std::sqrt(static_cast<double>(ov[p])));
  }
  const st::ZTestResult z = st::z_test(x, sx, e, se);
  INFO(z.message);
  CHECK(z.pass);
  CHECK(z.tested > mm.size() / 2);
  // The largest |z| misses a variance off by a constant factor; the sum of
  // z^2 over pixels (chi-square on the tested pixels, two-sided) does not.
  double z2 = 0;
  size_t nz = 0;
  for (size_t p = 0; p < x.size(); ++p) {
    const double v = sx[p] * sx[p] + se[p] * se[p];
    if (v > 0) z2 += (x[p] - e[p]) * (x[p] - e[p]) / v, ++nz;
  }
  const double qz = st::gamma_q(0.5 * static_cast<double>(nz), 0.5 * z2);
  INFO("sum z^2 " << z2 << " on " << nz << " pixels, upper p " << qz);
  CHECK(qz > 5e-4);
  CHECK(qz < 1 - 5e-4);
  // Scatter: per pixel, (K - 1) s^2 / Vbar ~ chi^2(K - 1), s^2 the chunk
  // means' sample variance and Vbar their mean estimated variance; summed
  // over pixels. 1/Vbar is biased up by about 2 / dof(Vbar) = 2 / (K (n - 1)).
  std::vector<CachedResult> parts;
  for (const auto& k : keys) parts.push_back(*cache.load(chunked.plan.job(k)));
  double stat = 0;
  size_t dof = 0;
  for (size_t p = 0; p < mm.size(); ++p) {
    double mean = 0, vbar = 0;
    for (const auto& c : parts) mean += c.out.channel("medium")[p], vbar += c.out.channel("medium.var")[p];
    mean /= k_chunks;
    vbar /= k_chunks;
    if (!(vbar > 0)) continue;
    double s2 = 0;
    for (const auto& c : parts) s2 += std::pow(c.out.channel("medium")[p] - mean, 2);
    stat += s2 / vbar;  // (K - 1) s^2 / Vbar with s^2 = sum / (K - 1)
    dof += static_cast<size_t>(k_chunks - 1);
  }
  REQUIRE(dof > 0);
  stat /= 1.0 + 2.0 / (k_chunks * (n - 1));
  const double q = st::gamma_q(0.5 * static_cast<double>(dof), 0.5 * stat);
  INFO("scatter statistic " << stat << " on " << dof << " dof, upper p " << q);
  CHECK(q > 5e-4);
  CHECK(q < 1 - 5e-4);
  fs::remove_all(dir);
}
