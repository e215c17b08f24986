// Extreme-case matrix (issue 8) for the path tracer: every case of
// extreme_cases.h (corners one at a time + the small pairwise design) at 8x6
// pixels and 4 passes; asserts finite, non-negative channels and the known
// limits of image_limits.h (Monte Carlo ones within 5 standard errors).
// max_depth is lowered to 256 so the albedo-1, sigma_t = 1e3 row (no
// absorption, ~4000 mean free paths of medium in view) stays fast; the
// truncation is the same in both runs of the albedo 1 vs 1-1e-9 comparison.
#include <catch2/catch.hpp>

#include "extreme_cases.h"
#include "image_limits.h"
#include "pathtracer/pathtracer_method.h"

using namespace bs;
using namespace bs::extreme;

TEST_CASE("extreme: path tracer", "[extreme][pathtracer]") {
  const std::vector<Case> cases = all_cases();
  const int k = GENERATE_COPY(range(0, static_cast<int>(cases.size())));
  const Case& c = cases[k];
  pt::PathTracerOptions o;
  o.max_depth = 256;
  const auto m = pt::make_pathtracer_method(o);
  const uint64_t passes = 4;
  INFO("pathtracer / " << c.name);
  const RunResult r = run_finite(*m, c, passes);
  CHECK(r.samples_done == passes);
  check_image_limits(c, r.out, [&](const Case& other) {
    std::string why;
    RunResult o2 = run_case(*m, other, passes, &why);
    REQUIRE(why.empty());
    return o2.out;
  });
}
