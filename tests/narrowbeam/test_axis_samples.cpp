// The narrow-beam axis step (issue 16, item 15): alpha and beta are linear
// between axis samples, and with z_max = 1e4 mean free paths the old default
// of 4096 samples (2.4 per step) put the proposed Psi's first bin 1.5% low
// (1024 samples: 32%), silently. Reference: the same scene with 2^20 samples
// (0.01 mean free paths per step), converged to 2e-5 in these bins.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/scene/scene.h"
#include "psi/psi_model.h"

namespace {

bs::Scene far_scene(int axis_samples) {
  const nlohmann::json j = {
      {"medium", {{"sigma_t", 1.0}, {"albedo", 0.95}}},
      {"phase", {{"type", "gaussian"}, {"B", 0.05}}},
      {"beams", {{{"position", {0, 0, 0}}, {"direction", {1, 0, 0}}, {"B_l", 0.005}, {"power", 1.0}}}},
      {"psi", {{"z_max", 1e4}, {"nz", 10}, {"r_max", 100}, {"nr", 5}}},
      {"narrowbeam", {{"axis_samples", axis_samples}}}};
  return bs::parse_scene(j, "test", ".");
}

bs::Image run(const bs::Scene& s) {
  bs::RunSettings rs;
  rs.quiet = true;
  return bs::nb::make_psi_method("proposed")->run(s, rs).out;
}

}  // namespace

TEST_CASE("proposed Psi: the default axis sampling resolves a 1e4 mean-free-path axis", "[psi][axis]") {
  const bs::Image ref = run(far_scene(1 << 20));
  const bs::Image def = run(far_scene(bs::nb::kDefaultAxisSamples));
  const bs::Image coarse = run(far_scene(1024));
  double worst = 0, worst_coarse = 0;
  for (int j = 0; j < 5; ++j) {  // the first z bin, where the coarse step hurts
    const double r = ref.channel("psi")[j];
    REQUIRE(r > 0);
    worst = std::max(worst, std::abs(def.channel("psi")[j] - r) / r);
    worst_coarse = std::max(worst_coarse, std::abs(coarse.channel("psi")[j] - r) / r);
  }
  const double est = std::stod(def.meta.at("axis_interpolation_error"));
  const double est_coarse = std::stod(coarse.meta.at("axis_interpolation_error"));
  INFO("first-bin error: default " << worst << " (estimate " << est << "), 1024 samples " << worst_coarse
                                   << " (estimate " << est_coarse << "); default used " << def.meta.at("axis_samples"));
  CHECK(worst < 2e-3);  // measured 4.5e-4 with 40000 samples; 1.5e-2 with the old 4096
  CHECK(worst_coarse > 0.1);  // the explicit value is used as given...
  CHECK(est < 0.02);          // ...and the estimate says which one to trust
  CHECK(est_coarse > 0.1);
  CHECK(std::stoi(def.meta.at("axis_samples")) == 40000);  // 1e4 mean free paths at 0.25 per step
}

TEST_CASE("axis samples: explicit values too coarse for the optical depth warn", "[psi][axis]") {
  const bs::Scene s = far_scene(16);
  const bs::nb::AxisMedium m = bs::nb::axis_medium(s, 0);
  const bs::nb::AxisSampling given = bs::nb::choose_axis_samples(m, 16, 1e4);
  CHECK(given.samples == 16);
  CHECK(given.warning.find("625 mean free paths per step") != std::string::npos);
  const bs::nb::AxisSampling fine = bs::nb::choose_axis_samples(m, 100000, 1e4);
  CHECK(fine.warning.empty());
  // Automatic: never below the default, capped (with a warning) at kMaxAutoAxisSamples.
  CHECK(bs::nb::choose_axis_samples(m, bs::nb::kDefaultAxisSamples, 8.0).samples == bs::nb::kDefaultAxisSamples);
  const bs::nb::AxisSampling huge = bs::nb::choose_axis_samples(m, bs::nb::kDefaultAxisSamples, 1e9);
  CHECK(huge.samples == bs::nb::kMaxAutoAxisSamples);
  CHECK(!huge.warning.empty());
}
