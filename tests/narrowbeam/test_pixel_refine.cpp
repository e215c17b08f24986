// Image-space refinement (render/pixel_refine.h) against the same renderer
// evaluating every pixel: within its tolerance on the scenes whose features a
// coarse grid could step over (the narrow core seen from the side, a pencil
// line between grid rows, a wide spot's edges, an occluding box), every pixel
// evaluated when the camera sits on the axis, bit-identical for any thread
// count, and the options read strictly and recorded only when given.
// Deterministic renderers: the comparisons are exact, not statistical.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/util/error.h"
#include "core/util/interrupt.h"
#include "core/util/parallel.h"
#include "render/render_methods.h"
#include "render/renderer.h"
#include "render_test_scenes.h"

using namespace bs;
using namespace bs::nb;

namespace {

struct Diff {
  double rel_l2 = 0;   // sqrt(sum d^2 / sum ref^2)
  double max_rel = 0;  // max |d| / max(ref, 1e-2 peak)
};

Diff diff(const Image& a, const Image& ref, const std::string& ch = "medium") {
  const auto& x = a.channel(ch);
  const auto& r = ref.channel(ch);
  double peak = 0, num = 0, den = 0;
  for (float v : r) peak = std::max(peak, static_cast<double>(v));
  Diff d;
  for (size_t i = 0; i < r.size(); ++i) {
    const double e = static_cast<double>(x[i]) - r[i];
    num += e * e;
    den += static_cast<double>(r[i]) * r[i];
    d.max_rel = std::max(d.max_rel, std::abs(e) / std::max(static_cast<double>(r[i]), 1e-2 * peak));
  }
  d.rel_l2 = den > 0 ? std::sqrt(num / den) : 0.0;
  return d;
}

RunResult render(const std::string& method, const nlohmann::json& j, int block, uint64_t steps = 8,
                 std::vector<std::string> sets = {}) {
  sets.push_back("narrowbeam.march=adaptive");
  if (block > 0) sets.push_back("narrowbeam.pixel_block=" + std::to_string(block));
  return make_render_method(method)->run(test::make(j, sets), test::quiet(steps));
}

double evaluated(const RunResult& r) { return std::stod(r.out.meta.at("pixels_evaluated_fraction")); }

}  // namespace

TEST_CASE("pixel refinement: within its tolerance of every pixel evaluated", "[render][refine]") {
  struct Case {
    const char* what;
    const char* method;
    nlohmann::json scene;
    int block;
  };
  nlohmann::json wide = test::side_scene(160, 120);  // a spot beam, seen obliquely: edges, not a line
  wide["beams"][0]["B_l"] = 0.15;
  wide["beams"][0]["direction"] = {1, 0.3, -0.4};
  nlohmann::json pencil = test::side_scene(160, 120);  // a line no grid row need meet
  pencil["beams"][0]["B_l"] = 0.0;
  pencil["beams"][0]["position"] = {-4, 0.137, 0};
  nlohmann::json boxed = test::side_scene(160, 120);  // a box in front of the shaft: occlusion edges
  boxed["geometry"] = nlohmann::json::parse(R"([{"type": "box", "min": [-0.7, -0.4, 1.0], "max": [0.9, 0.5, 1.5]}])");
  const Case cases[] = {
      {"side view, proposed", "proposed", test::side_scene(160, 120), 8},
      {"side view, proposed, block 16", "proposed", test::side_scene(160, 120), 16},
      {"wide spot, proposed", "proposed", wide, 8},
      {"pencil line, single", "single", pencil, 16},
      {"pencil line, proposed", "proposed", pencil, 16},
      {"occluding box, proposed", "proposed", boxed, 8},
      {"side view, direct", "direct", test::side_scene(160, 120), 8},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const RunResult all = render(c.method, c.scene, 0), fast = render(c.method, c.scene, c.block);
    const Diff d = diff(fast.out, all.out);
    CAPTURE(d.rel_l2, d.max_rel, evaluated(fast));
    // The tolerance (0.01) bounds each test pixel's miss relative to the
    // pixel; the image as a whole does better, and no pixel misses by more
    // than a few times it.
    CHECK(d.rel_l2 <= 0.01);
    CHECK(d.max_rel <= 0.05);
    CHECK(evaluated(fast) < 0.6);  // it does leave pixels out
    CHECK(diff(fast.out, all.out, "single").rel_l2 <= 0.01);
  }
}

TEST_CASE("pixel refinement: the beam's axis is always refined to single pixels", "[render][refine]") {
  // A pencil line 0.137 above the grid row through the centre at block 16:
  // without the axis test the grid's corners and test pixels all lie off
  // the line and see only the dim halo. Every pixel the line crosses must
  // be evaluated, so its single scattering is the exact footprint mean.
  // Also a line through the outer half of the top row (y = 4.60; the row's
  // centre is at 4.580 and the image's edge at 4.619), outside every pixel
  // centre.
  const double y = GENERATE(0.137, 4.60);
  CAPTURE(y);
  nlohmann::json pencil = test::side_scene(160, 120);
  pencil["beams"][0]["B_l"] = 0.0;
  pencil["beams"][0]["position"] = {-4, y, 0};
  const RunResult all = render("single", pencil, 0), fast = render("single", pencil, 16);
  const auto& a = all.out.channel("single");
  const auto& f = fast.out.channel("single");
  double peak = 0;
  for (float v : a) peak = std::max(peak, static_cast<double>(v));
  size_t line = 0;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i] > 0) {
      ++line;
      CHECK(f[i] == a[i]);
    }
  CHECK(line > 100);
}

TEST_CASE("pixel refinement: a camera on the beam's axis evaluates every pixel", "[render][refine]") {
  // The plane test cannot tell sides when the camera is on the axis line: it
  // refines everything, so the image is the per-pixel one exactly.
  nlohmann::json j = test::side_scene(48, 36);
  j["beams"][0]["position"] = {0, 0, 0};
  j["beams"][0]["direction"] = {0, 0, 1};
  j["beams"][0]["B_l"] = 0.1;
  const RunResult all = render("proposed", j, 0), fast = render("proposed", j, 8);
  CHECK(evaluated(fast) == 1.0);
  CHECK(fast.out.channel("medium") == all.out.channel("medium"));
}

TEST_CASE("pixel refinement: an interrupt leaves a filled image, flagged", "[render][refine]") {
  // A signal before the first pass: nothing is evaluated, every pixel is
  // filled (from blank corners), and the result says interrupted.
  const nlohmann::json j = test::side_scene(64, 48);
  set_interrupted(true);
  const RunResult r = render("proposed", j, 8);
  set_interrupted(false);
  CHECK(r.interrupted);
  CHECK(r.samples_done == 0);
  CHECK(evaluated(r) == 0.0);
  for (float v : r.out.channel("tube_fraction")) CHECK(v == 0.0f);
  // Uninterrupted: the same call evaluates pixels and fills the rest.
  const RunResult ok = render("proposed", j, 8);
  CHECK_FALSE(ok.interrupted);
  CHECK(evaluated(ok) > 0.0);
}

TEST_CASE("pixel refinement: bit-identical for any thread count", "[render][refine]") {
  const nlohmann::json j = test::side_scene(160, 120);
  RunResult one, two;
  {
    ThreadLimit t(1);
    one = render("proposed", j, 8);
  }
  {
    ThreadLimit t(2);
    two = render("proposed", j, 8);
  }
  for (const char* ch : {"medium", "single", "multiple", "tube_fraction"}) CHECK(one.out.channel(ch) == two.out.channel(ch));
  CHECK(one.out.meta.at("pixels_evaluated_fraction") == two.out.meta.at("pixels_evaluated_fraction"));
}

TEST_CASE("pixel refinement: options read strictly, recorded only when given", "[render][refine][scene]") {
  const nlohmann::json j = test::side_scene();
  CHECK_FALSE(test::make(j).effective["narrowbeam"].contains("pixel_block"));
  CHECK_FALSE(test::make(j).effective["narrowbeam"].contains("pixel_tolerance"));
  const Scene s = test::make(j, {"narrowbeam.pixel_block=8"});
  CHECK(s.narrowbeam.pixel_block == 8);
  CHECK(s.effective["narrowbeam"]["pixel_tolerance"] == 0.01);
  CHECK_THROWS_AS(test::make(j, {"narrowbeam.pixel_block=0"}), InputError);
  CHECK_THROWS_AS(test::make(j, {"narrowbeam.pixel_block=65"}), InputError);
  CHECK_THROWS_AS(test::make(j, {"narrowbeam.pixel_tolerance=0"}), InputError);
  CHECK_THROWS_AS(test::make(j, {"narrowbeam.pixel_tolerance=2"}), InputError);
  // Block 1 is every pixel: the image of the plain loop, bit for bit.
  CHECK(render("proposed", j, 1).out.channel("medium") == render("proposed", j, 0).out.channel("medium"));
}
