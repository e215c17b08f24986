// Single scattering against the exact 1-D airlight integral (docs/paper-notes.md,
// "Exact references"): per pixel, the reference is the pixel-footprint mean of
//   L = sigma_s / h  int_{theta_a}^{theta_b} rho p(cos) I(w) T_cam T_light d theta
// (t = Delta + h tan theta, so dt / s^2 = d theta / h), integrated by adaptive
// Gauss-Kronrod in theta and an 8 x 8 Gauss-Legendre rule over the pixel.
// Homogeneous media use the closed form exp(-sigma_t h (tan + sec)); layered
// media core's closed-form column. The tracer runs with max_depth = 1 and
// every strategy (and each of equiangular and beam-profile alone).
#include <catch2/catch.hpp>

#include "core/util/quadrature.h"
#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;
using nlohmann::json;

namespace {

double airlight(const Scene& sc, const Ray& r) {
  const BeamLight& b = sc.beams[0];
  const Medium& m = sc.medium;
  const double delta = dot(b.position() - r.o, r.d);
  const Vec3 foot = r.at(delta) - b.position();
  const double h = length(foot);
  const double ta = std::atan2(-delta, h), tb = 0.5 * kPi;
  const bool homog = m.homogeneous();
  auto f = [&](double theta) {
    const double t = delta + h * std::tan(theta);
    const Vec3 y = r.at(t);
    const Vec3 w = normalize(y - b.position());
    double T;
    if (homog) {
      T = std::exp(-m.sigma_t * (t + h / std::cos(theta)));
    } else {
      T = m.transmittance(r, 0, t) * m.transmittance(Ray{b.position(), w}, 0, length(y - b.position()));
    }
    if (!(T > 0)) return 0.0;  // far down an exponential profile rho overflows while T underflows
    return m.rho(y) * sc.phase->eval(w, -r.d) * b.intensity(w) * T;
  };
  return m.sigma_s / h * integrate(f, ta, tb - 1e-12, 1e-10, 0, 20000).value;
}

std::vector<double> reference(const Scene& sc) {
  const Camera& cam = *sc.camera;
  const double* x;
  const double* wt;
  gauss_legendre(8, &x, &wt);
  std::vector<double> ref(static_cast<size_t>(cam.width()) * cam.height());
  for (int j = 0; j < cam.height(); ++j)
    for (int i = 0; i < cam.width(); ++i) {
      double sum = 0;
      for (int a = 0; a < 8; ++a)
        for (int c = 0; c < 8; ++c)
          sum += 0.25 * wt[a] * wt[c] * airlight(sc, cam.generate_ray(i + 0.5 + 0.5 * x[a], j + 0.5 + 0.5 * x[c]));
      ref[static_cast<size_t>(j) * cam.width() + i] = sum;
    }
  return ref;
}

json base_scene(const json& phase, const json& density) {
  json j = {{"medium", {{"sigma_t", 0.3}, {"albedo", 0.8}}},
            {"phase", phase},
            {"beams", json::array({{{"position", {-6, 0.5, -1}}, {"direction", {1, 0.05, 0.1}}, {"B_l", 0.3}, {"power", 2.0}}})},
            {"camera",
             {{"position", {0, 0, 5}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov_deg", 50}, {"width", 10}, {"height", 8}}}};
  if (!density.is_null()) j["medium"]["density"] = density;
  return j;
}

void check(const json& j, const std::string& strategies, uint64_t spp) {
  const Scene sc = ptt::scene_from(j);
  PathTracerOptions o;
  set_strategies(o, strategies);
  o.max_depth = 1;
  const RunResult r = ptt::render(sc, o, spp);
  const auto ref = reference(sc);
  const auto est = ptt::chan(r.out, "total");
  const auto se = ptt::se_of(r.out, "total");
  const auto z = bs::test::z_test(est, se, ref, {}, 1e-3);
  INFO(strategies << ": " << z.message);
  CHECK(z.pass);
  // The single channel is all of it at max_depth 1, and nothing is multiple.
  CHECK(ptt::chan(r.out, "single") == est);
  for (double v : ptt::chan(r.out, "multiple")) CHECK(v == 0.0);
  // Not vacuous: the image has signal well above its noise.
  double sum = 0, sum_se2 = 0;
  for (size_t i = 0; i < est.size(); ++i) sum += ref[i], sum_se2 += se[i] * se[i];
  CHECK(sum > 20 * std::sqrt(sum_se2));
  // And the image sum, a single comparison with sqrt(pixels) less noise.
  double sum_est = 0;
  for (double v : est) sum_est += v;
  const double z_sum = (sum_est - sum) / std::sqrt(sum_se2);
  INFO("image sum " << sum_est << " vs " << sum << ", relative se " << std::sqrt(sum_se2) / sum << ", z " << z_sum);
  CHECK(std::abs(z_sum) < 3.9);
}

}  // namespace

TEST_CASE("single scattering, isotropic phase, homogeneous medium", "[pathtracer][single]") {
  const json j = base_scene({{"type", "isotropic"}}, nullptr);
  check(j, "full", 2048);
  check(j, "eq", 512);
  check(j, "bp", 512);
}

TEST_CASE("single scattering, Gaussian phase, homogeneous medium", "[pathtracer][single]") {
  check(base_scene({{"type", "gaussian"}, {"B", 0.4}}, nullptr), "full", 2048);
}

TEST_CASE("single scattering, isotropic phase, layered medium", "[pathtracer][single]") {
  const json dens = {{"type", "exponential"}, {"rho0", 1.0}, {"h_ref", 0.0}, {"scale_height", 1.5}, {"axis", {0, 1, 0}}};
  check(base_scene({{"type", "isotropic"}}, dens), "full", 2048);
}

TEST_CASE("single scattering, Gaussian phase, layered table medium in a slab", "[pathtracer][single]") {
  json j = base_scene({{"type", "gaussian"}, {"B", 0.4}},
                      {{"type", "table"}, {"h", {-1, 0, 1.5}}, {"rho", {0.5, 1.5, 0.2}}, {"axis", {0, 1, 0}}});
  j["medium"]["slab"] = {{"z0", -1.2}, {"z1", 1.8}};
  check(j, "full", 2048);
}
