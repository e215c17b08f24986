// `single` against the exact airlight integral (docs/paper-notes.md): for a homogeneous
// medium, in the angle theta of the foot-point parametrisation,
//   L = (sigma_s / h) e^{-sigma_t Delta} int p(cos) I(psi) e^{-sigma_t h (tan + sec)} d theta,
// here with the beam's radiant intensity I(psi) in place of the isotropic I.
// The reference is an independent 1-D quadrature over many equal panels.
#include <catch2/catch.hpp>

#include "core/util/quadrature.h"
#include "render/renderer.h"
#include "render_test_scenes.h"

using namespace bs;
using namespace bs::nb;

namespace {

double airlight(const Scene& s, const Ray& ray, double t_end) {
  const BeamLight& b = s.beams[0];
  const double sigma_t = s.medium.sigma_t * s.medium.density.rho0, sigma_s = s.medium.sigma_s * s.medium.density.rho0;
  const double delta = dot(b.position() - ray.o, ray.d);
  const Vec3 foot = ray.at(delta);
  const double h = length(foot - b.position());
  const Vec3 n = (foot - b.position()) / h;
  const double ta = std::atan2(-delta, h), tb = std::atan2(t_end - delta, h);
  const auto f = [&](double th) {
    const Vec3 wi = n * std::cos(th) + ray.d * std::sin(th);  // light's propagation direction at the point
    return s.phase->eval(wi, -ray.d) * b.intensity(wi) * std::exp(-sigma_t * h * (std::tan(th) + 1.0 / std::cos(th)));
  };
  double sum = 0;
  const int panels = 400;
  for (int i = 0; i < panels; ++i)
    sum += integrate(f, ta + (tb - ta) * i / panels, ta + (tb - ta) * (i + 1) / panels, 1e-12, 0.0, 200).value;
  return sigma_s / h * std::exp(-sigma_t * delta) * sum;
}

void check_against_airlight(const Scene& s) {
  const RunResult r = make_render_method("single")->run(s, test::quiet());
  const std::vector<float>& img = r.out.channel("medium");
  const Camera& cam = s.require_camera();
  double worst = 0;
  int checked = 0;
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      const double ref = airlight(s, cam.generate_ray(x + 0.5, y + 0.5), kInf);
      const double got = img[static_cast<size_t>(y) * cam.width() + x];
      // float32 storage: 1e-4 relative is far above its 6e-8 rounding.
      if (ref > 1e-30) {
        worst = std::max(worst, std::abs(got - ref) / ref);
        ++checked;
      }
    }
  INFO("pixels checked " << checked << ", worst relative error " << worst);
  CHECK(checked > cam.width() * cam.height() / 2);
  CHECK(worst < 1e-4);
}

}  // namespace

TEST_CASE("single matches the exact airlight integral, side view", "[render][single]") {
  // axis_length 60: light beyond 60 mean free paths of the source is e^-60, below any tolerance.
  check_against_airlight(test::make(test::side_scene(16, 12), {"narrowbeam.axis_length=60"}));
}

TEST_CASE("single matches the exact airlight integral, wide beam, HG phase, looking at the source",
          "[render][single]") {
  nlohmann::json j = test::side_scene(16, 12);
  j["phase"] = {{"type", "henyey_greenstein"}, {"g", 0.7}};
  j["beams"][0]["B_l"] = 0.3;
  j["beams"][0]["power"] = 2.5;
  j["medium"] = {{"sigma_t", 0.5}, {"albedo", 0.8}};
  j["camera"]["position"] = {3, 1, 2};
  j["camera"]["look_at"] = {-4, 0, 0};
  check_against_airlight(test::make(j, {"narrowbeam.axis_length=120"}));
}

TEST_CASE("single: beam pointing at the camera", "[render][single]") {
  nlohmann::json j = test::side_scene(12, 12);
  j["beams"][0]["direction"] = {4, 0, 8};
  j["beams"][0]["B_l"] = 0.02;
  check_against_airlight(test::make(j, {"narrowbeam.axis_length=60"}));
}

TEST_CASE("single: a pencil beam's pixels carry the line's exact irradiance", "[render][single][pencil]") {
  // Pixel means over their footprints: sum_i L_i A cos^3(theta_i) over the
  // image must be the irradiance int dE of the (fully visible) beam segment.
  nlohmann::json j = test::side_scene(16, 12);
  j["beams"][0]["B_l"] = 0;
  j["beams"][0]["position"] = {-0.3, 0.02, 0};
  j["camera"]["fov_deg"] = 5;
  j["phase"]["B"] = 0.5;
  const Scene s = test::make(j, {"narrowbeam.axis_length=0.6"});
  const Camera& cam = s.require_camera();
  for (const std::string& m : {std::string("single"), std::string("proposed")}) {
    const RunResult r = make_render_method(m)->run(s, test::quiet(16));
    const std::vector<float>& img = r.out.channel("single");
    double sum = 0;
    int lit = 0;
    for (int y = 0; y < cam.height(); ++y)
      for (int x = 0; x < cam.width(); ++x) {
        const double c = dot(cam.generate_ray(x + 0.5, y + 0.5).d, cam.forward());
        sum += img[static_cast<size_t>(y) * cam.width() + x] * cam.pixel_area() * c * c * c;
        lit += img[static_cast<size_t>(y) * cam.width() + x] > 0;
      }
    const BeamLight& b = s.beams[0];
    const auto dE = [&](double z) {
      const Vec3 y = b.position() + b.direction() * z, v = y - cam.position();
      const double dist = length(v);
      return s.medium.sigma_s * b.power() * std::exp(-s.medium.sigma_t * (z + dist)) *
             s.phase->eval(b.direction(), -v / dist) / (dist * dist);
    };
    const double ref = integrate(dE, 0.0, 0.6, 1e-12).value;
    INFO(m << ": pixels lit " << lit << ", sum " << sum << ", reference " << ref);
    CHECK(lit >= 8);
    // cos^3 is taken at the pixel centre: its variation inside a pixel of 0.4 deg is < 1e-5.
    CHECK(sum == Approx(ref).epsilon(1e-4));
  }
}
