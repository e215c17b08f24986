// Extreme-case matrix (issue 8) for photon counting: every non-camera case of
// extreme_cases.h (corners one at a time + the small pairwise design) with
// 2000 photons on an 8 x 6 grid; asserts finite, non-negative Psi, order and
// variance channels, zero Psi without scattering, an energy balance of zero
// (launched = absorbed + escaped + killed - gained, meta "totals") and, for
// albedo 1e-6, that order 1 carries all but O(albedo) of the scattered fluence.
// Rows with no absorption (albedo >= 1 - 1e-9) at sigma_t = 1e3 are left out:
// a photon there diffuses through ~4000 mean free paths of grid (~1e5
// collisions each), a cost, not a robustness question; albedo 1 and
// sigma_t = 1e3 are each covered with the other at its base value.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "extreme_cases.h"
#include "photon_count/photon_count_method.h"
#include "psi_limits.h"

using namespace bs;
using namespace bs::extreme;

TEST_CASE("extreme: photon counting", "[extreme][photon_count]") {
  std::vector<Case> cases;
  for (Case& c : psi_cases())
    if (c.name != "albedo=1, sigma_t=1e3") cases.push_back(std::move(c));
  const int k = GENERATE_COPY(range(0, static_cast<int>(cases.size())));
  const Case& c = cases[k];
  const auto m = pc::make_photon_count_method();
  INFO("photon_count / " << c.name);
  const RunResult r = run_finite(*m, c, 2000);
  check_psi_zero_limits(c, r.out);
  const nlohmann::json totals = nlohmann::json::parse(r.out.meta.at("totals"));
  const double residual = totals.at("energy_balance_residual").get<double>();
  INFO("energy balance residual " << residual);
  CHECK(std::isfinite(residual));
  CHECK(std::abs(residual) <= 1e-9);
  if (c.name == "albedo=1e-6") {
    const double all = channel_sum(r.out, "psi"), o1 = channel_sum(r.out, "order1");
    INFO("psi " << all << " order1 " << o1);
    CHECK(all > 0);
    CHECK(std::abs(all - o1) <= 1e-4 * all);
  }
}
