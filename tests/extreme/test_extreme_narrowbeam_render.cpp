// Extreme-case matrix (issue 8) for the narrow-beam renderers single, direct,
// proposed: every case of extreme_cases.h (corners one at a time + the small
// pairwise design) at 8x6 pixels; asserts finite, non-negative channels and the
// known limits of image_limits.h. A renderer may refuse a case only with an
// InputError listed in refusals() below.
#include <catch2/catch.hpp>

#include "extreme_cases.h"
#include "image_limits.h"
#include "render/renderer.h"

using namespace bs;
using namespace bs::extreme;

TEST_CASE("extreme: narrow-beam renderers", "[extreme][narrowbeam]") {
  const std::string method = GENERATE(as<std::string>{}, "single", "direct", "proposed");
  const std::vector<Case> cases = all_cases();
  const int k = GENERATE_COPY(range(0, static_cast<int>(cases.size())));
  const Case& c = cases[k];
  const auto m = nb::make_render_method(method);
  const uint64_t steps = 32;
  INFO(method << " / " << c.name);
  std::string refused;
  const RunResult r = run_case(*m, c, steps, &refused);
  INFO("refused: " << refused);
  // Legitimately undefined, refused with an InputError by design: Eq. 15 of
  // a pencil beam diverges at every pixel of a camera on its axis.
  if (method == "direct" && c.name == "B_l=0, beam at the camera") {
    REQUIRE(refused.find("diverge") != std::string::npos);
    return;
  }
  REQUIRE(refused.empty());
  std::string first;
  const int bad = count_bad(r.out, &first);
  INFO("first bad value: " << first);
  CHECK(bad == 0);
  check_image_limits(c, r.out, [&](const Case& other) {
    std::string why;
    RunResult o = run_case(*m, other, steps, &why);
    REQUIRE(why.empty());
    return o.out;
  });
}
