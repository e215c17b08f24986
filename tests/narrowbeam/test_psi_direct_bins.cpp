// The `direct` Psi model's bins are bin averages (issue 16, item 16): in the
// first z bin the integrand behaves like exp(-r^2 / (c z^2)) as z -> 0, which
// the fixed 6-point rule over z missed by up to 2e-3. Reference: the same
// formula (Eq. 15 integrated over s, psi_direct.cpp's header), homogeneous
// medium, paper variant, written out here and averaged over the bin by nested
// adaptive quadrature to 1e-11 on panels refined geometrically towards z = 0.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/util/quadrature.h"
#include "core/scene/scene.h"
#include "psi/psi_model.h"

namespace {

// Paper-like medium and beam; the grid of scenes/paper_like.json (dz = 0.1, dr = 0.025), cut short.
constexpr double kSigmaS = 0.95, kSigmaA = 0.05, kB = 0.05, kBl = 0.005;

double reference_bin(int i, int j, double dz, double dr) {
  const double r0 = j * dr, r1 = (j + 1) * dr, area = bs::kPi * (r1 * r1 - r0 * r0);
  const auto column = [&](double z) {
    const auto f = [&](double zp) {
      const double d = z - zp;
      const double s2 = 2.0 * (kBl * z * z + kB * d * d + kSigmaS * kB * d * z * z);  // X = A-hat z^2, rho = 1
      if (!(s2 > 0)) return 0.0;
      const double ann = (std::exp(-r0 * r0 / (2 * s2)) - std::exp(-r1 * r1 / (2 * s2))) / area;
      return kSigmaS * std::exp(-kSigmaS * zp) * ann;
    };
    double sum = 0;  // panels refined towards z' = z, where the Gaussians are narrowest
    for (int k = 0; k < 12; ++k) {
      const double a = z * (1 - std::ldexp(1.0, -k)), b = z * (1 - std::ldexp(1.0, -k - 1));
      sum += bs::integrate(f, a, b, 1e-12, 0.0, 4000).value;
    }
    sum += bs::integrate(f, z * (1 - std::ldexp(1.0, -12)), z, 1e-12, 0.0, 4000).value;
    return std::exp(-kSigmaA * z) * sum;
  };
  const double z0 = i * dz, z1 = z0 + dz;
  double sum = 0;
  if (i == 0) {
    for (int k = 30; k >= 1; --k) sum += bs::integrate(column, std::ldexp(dz, -k), std::ldexp(dz, -k + 1), 1e-11, 0.0, 4000).value;
  } else {
    sum = bs::integrate(column, z0, z1, 1e-11, 0.0, 4000).value;
  }
  return sum / dz;
}

}  // namespace

TEST_CASE("direct: the first z bins are bin averages to 1e-6", "[psi][direct]") {
  const nlohmann::json j = {
      {"medium", {{"sigma_s", kSigmaS}, {"sigma_a", kSigmaA}}},
      {"phase", {{"type", "gaussian"}, {"B", kB}}},
      {"beams", {{{"position", {0, 0, 0}}, {"direction", {0, 0, 1}}, {"B_l", kBl}, {"power", 1.0}}}},
      {"psi", {{"z_max", 0.2}, {"nz", 2}, {"r_max", 0.4}, {"nr", 16}}}};
  const bs::Scene s = bs::parse_scene(j, "test", ".");
  bs::RunSettings rs;
  rs.quiet = true;
  const bs::RunResult r = bs::nb::make_psi_method("direct")->run(s, rs);
  const std::vector<float>& psi = r.out.channel("psi");
  double worst[2] = {0, 0};
  for (int i = 0; i < 2; ++i)
    for (int jr = 0; jr < s.psi.nr; ++jr) {
      const double ref = reference_bin(i, jr, s.psi.dz(), s.psi.dr());
      const double got = psi[static_cast<size_t>(i) * s.psi.nr + jr];
      // Relative to the row's first bin (the largest): far bins are tiny.
      const double scale = reference_bin(i, 0, s.psi.dz(), s.psi.dr());
      worst[i] = std::max(worst[i], std::abs(got - ref) / scale);
    }
  INFO("largest error relative to the row's peak: z bin 0 " << worst[0] << ", z bin 1 " << worst[1]);
  CHECK(worst[0] < 1e-6);  // float storage ~6e-8
  CHECK(worst[1] < 1e-6);
}
