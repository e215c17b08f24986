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
  Case c = cases[k];
  // `single` in a layered or bounded medium takes its general 3-D path (one
  // line integral per (direction, mu node) at 8 azimuths of x when the layers
  // are tilted against the beam: ~1e5 line integrals per bin, ~2e6 in the
  // graded first bin). The checks here are finiteness and limits, so those
  // cases run on a 2 x 2 grid over z in [0, 4], r in [0, 0.5] (the axis bin,
  // the source bin, the 1e6 jump at r = 0.2 and the zero layer at z 1.5..2.5
  // still inside). The jump across the beam, once a hang (> 200 s on 8 x 6:
  // the line quadrature did not split at the layer boundaries), runs here too.
  if (model == "single" && !make_scene(c.sets).medium.homogeneous()) {
    c.sets.push_back("psi.nz=2");
    c.sets.push_back("psi.nr=2");
    c.sets.push_back("psi.r_max=0.5");
  }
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
