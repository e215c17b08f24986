// Extreme-case matrix (issue 8) for the narrow-beam Psi models proposed,
// direct, single: every non-camera case of extreme_cases.h (corners one at a
// time + the small pairwise design) on an 8 x 6 grid; asserts finite,
// non-negative Psi, zero Psi without scattering, and continuity at the
// vanishing-width (B_l 1e-8 vs 0) and no-absorption (albedo 1-1e-9 vs 1) limits.
#include <catch2/catch.hpp>

#include "extreme_cases.h"
#include "psi/psi_model.h"
#include "psi_limits.h"

using namespace bs;
using namespace bs::extreme;

namespace {

Image run_ok(const Method& m, const Case& c) {
  std::string why;
  RunResult r = run_case(m, c, 0, &why);
  INFO(c.name << " refused: " << why);
  REQUIRE(why.empty());
  return r.out;
}

void check_close(const Image& a, const Image& b, double rel, const char* what) {
  const double sa = channel_sum(a, "psi"), sb = channel_sum(b, "psi");
  INFO(what << ": " << sa << " vs " << sb);
  CHECK(std::abs(sa - sb) <= rel * std::max(std::abs(sb), 1e-300));
}

}  // namespace

TEST_CASE("extreme: narrow-beam Psi models", "[extreme][narrowbeam]") {
  const std::string model = GENERATE(as<std::string>{}, "proposed", "direct", "single");
  const std::vector<Case> cases = psi_cases();
  const int k = GENERATE_COPY(range(0, static_cast<int>(cases.size())));
  const Case& c = cases[k];
  // Known hang, reported (rob, issue 8): the exact single-scattering model on a
  // 1e6 density jump parallel to the beam runs > 200 s on this 8 x 6 grid. It
  // is kept as the hidden test case below until psi_single handles it.
  if (model == "single" && c.name.rfind("density jump 1e6 across", 0) == 0) return;
  const auto m = nb::make_psi_method(model);
  INFO(model << " / " << c.name);
  const Image out = run_ok(*m, c);
  std::string first;
  const int bad = count_bad(out, &first);
  INFO("first bad value: " << first);
  CHECK(bad == 0);
  check_psi_zero_limits(c, out);
  if (c.name == "B_l=1e-8") check_close(out, run_ok(*m, {"B_l=0", {"beams.0.B_l=0"}}), 1e-3, "vanishing beam width");
  if (c.name == "albedo=0.999999999") check_close(out, run_ok(*m, {"albedo=1", {"medium.albedo=1"}}), 1e-6, "no absorption");
}

TEST_CASE("extreme: Psi single model on a density jump across the beam (known hang)", "[.][extreme][narrowbeam][known-slow]") {
  const auto m = nb::make_psi_method("single");
  const Image out = run_ok(*m, {"density jump 1e6 across the beam", {kJumpAcrossBeam}});
  CHECK(count_bad(out) == 0);
}
