// The proposed ray marcher: its single-scattering part equals `single`, the
// boundary tube drops no more than Psi_th implies, the adaptive and the
// uniform march converge to the same image, the tube intersection is
// exact against brute-force sampling of the tube radius, and the fast
// function forms of the marcher (fast_math.h) agree with long-double libm.
#include <catch2/catch.hpp>

#include "core/util/quadrature.h"
#include "core/util/rng.h"
#include "render/boundary_tube.h"
#include "render/fast_math.h"
#include "render/ms_phase.h"
#include "render/proposed_beam.h"
#include "render/renderer.h"
#include "render_test_scenes.h"

using namespace bs;
using namespace bs::nb;

namespace {

const std::vector<float>& ch(const RunResult& r, const std::string& c) { return r.out.channel(c); }

RunResult render(const std::string& method, const Scene& s, uint64_t steps = 0) {
  return make_render_method(method)->run(s, test::quiet(steps));
}

double max_of(const std::vector<float>& v) { return *std::max_element(v.begin(), v.end()); }

}  // namespace

TEST_CASE("proposed: its single-scattering part equals `single`", "[render][proposed]") {
  for (const std::string march : {"adaptive", "uniform", "adaptive-layered"}) {
    nlohmann::json j = test::side_scene(16, 12);
    if (march == "adaptive-layered")  // the general (not homogeneous) code path
      j["medium"]["density"] = {{"type", "exponential"}, {"axis", {0, 1, 1}}, {"rho0", 1.0}, {"scale_height", 2.0}};
    const std::string scheme = march == "uniform" ? "uniform" : "adaptive";
    const Scene s = test::make(j, {"narrowbeam.march=" + scheme, "narrowbeam.tube=false"});
    const RunResult ref = render("single", s);
    const RunResult p = render("proposed", s, scheme == "adaptive" ? 2048 : 8192);
    const auto& a = ch(ref, "medium");
    const auto& b = ch(p, "single");
    const double peak = max_of(a);
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]) / (std::abs(a[i]) + 1e-3 * peak));
    INFO(march << ": worst |proposed.single - single| / (single + 1e-3 peak) = " << worst);
    CHECK(worst < 2e-3);
  }
}

TEST_CASE("proposed: tube off minus tube on is below the bound Psi_th implies", "[render][proposed][tube]") {
  for (const std::string th : {"1e-3", "1e-2"}) {
    const Scene on = test::make(test::side_scene(20, 15), {"narrowbeam.march=adaptive", "narrowbeam.psi_threshold=" + th});
    const Scene off = test::make(test::side_scene(20, 15), {"narrowbeam.march=adaptive", "narrowbeam.tube=false",
                                                           "narrowbeam.psi_threshold=" + th});
    const RunResult a = render("proposed", on, 2048), b = render("proposed", off, 2048);
    const Geometry geo;
    const ProposedBeam beam(on, geo, 0, render_options(on, test::quiet(2048)));
    const Camera& cam = on.require_camera();
    int violations = 0, cut = 0;
    double worst = 0;
    for (int y = 0; y < cam.height(); ++y)
      for (int x = 0; x < cam.width(); ++x) {
        const size_t i = static_cast<size_t>(y) * cam.width() + x;
        const double bound = beam.tube_cut_bound(cam.generate_ray(x + 0.5, y + 0.5), kInf);
        const double diff = ch(b, "medium")[i] - ch(a, "medium")[i];
        // The march itself differs between the two intervals by its own error (~1e-4 relative here).
        const double slack = 2e-3 * ch(b, "medium")[i] + 1e-9;
        if (diff > 0) ++cut;
        if (std::abs(diff) > bound + slack) ++violations;
        worst = std::max(worst, (std::abs(diff) - slack) / (bound + 1e-30));
      }
    INFO("threshold " << th << ": pixels with a cut " << cut << ", worst (|diff| - slack) / bound " << worst);
    CHECK(violations == 0);
    CHECK(cut > 0);  // the tube does cut something, so the check is not vacuous
  }
}

TEST_CASE("proposed: adaptive and uniform marches converge to the same image", "[render][proposed][march]") {
  const Scene su = test::make(test::side_scene(16, 12), {"narrowbeam.march=uniform"});
  const Scene sa = test::make(test::side_scene(16, 12), {"narrowbeam.march=adaptive"});
  const RunResult u = render("proposed", su, 16384), a = render("proposed", sa, 4096);
  for (const std::string c : {"single", "multiple"}) {
    const auto& x = ch(u, c);
    const auto& y = ch(a, c);
    const double peak = max_of(y);
    double worst = 0, l1 = 0, l1ref = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      worst = std::max(worst, std::abs(x[i] - y[i]) / (std::abs(y[i]) + 1e-3 * peak));
      l1 += std::abs(x[i] - y[i]);
      l1ref += std::abs(y[i]);
    }
    INFO(c << ": worst " << worst << ", relative L1 " << l1 / l1ref);
    CHECK(worst < 5e-3);
    CHECK(l1 / l1ref < 1e-3);
  }
}

TEST_CASE("boundary tube: hull equals brute-force sampling of r <= R(z)", "[render][tube]") {
  const Scene s = test::make(test::side_scene(8, 6), {"narrowbeam.psi_threshold=1e-3", "narrowbeam.axis_length=12"});
  const Geometry geo;
  const ProposedBeam beam(s, geo, 0, render_options(s, test::quiet()));
  const BoundaryTube& tube = beam.tube();
  const BeamLight& b = s.beams[0];
  Sampler rng(7, 0);
  int hits = 0;
  for (int k = 0; k < 400; ++k) {
    // Rays from random points around the beam toward random points near the axis.
    const Vec3 o{-6 + 16 * rng.next(), -3 + 6 * rng.next(), -3 + 6 * rng.next()};
    const Vec3 target{-4 + 14 * rng.next(), -0.5 + rng.next(), -0.5 + rng.next()};
    const Ray ray{o, normalize(target - o)};
    const double t_end = 30;
    double lo = kInf, hi = -kInf;
    const int n = 60000;
    for (int i = 0; i <= n; ++i) {
      const double t = t_end * i / n;
      const Vec3 q = b.frame().to_local(ray.at(t) - b.position());
      const bool in_tube = q.z >= 0 && q.z <= tube.length() && std::hypot(q.x, q.y) <= tube.radius(q.z);
      const bool in_ball = length(ray.at(t) - b.position()) <= tube.ball_radius();
      if (in_tube || in_ball) {
        lo = std::min(lo, t);
        hi = std::max(hi, t);
      }
    }
    double t0, t1;
    const bool got = tube.hull(ray, t_end, &t0, &t1);
    const double step = t_end / n;
    if (hi > lo) {
      ++hits;
      REQUIRE(got);
      CHECK(t0 <= lo + 1e-9);
      CHECK(t0 >= lo - step - 1e-9);
      CHECK(t1 >= hi - 1e-9);
      CHECK(t1 <= hi + step + 1e-9);
    } else if (got) {
      CHECK(t1 - t0 < 2 * step);  // grazing: inside for less than one sampling step
    }
  }
  CHECK(hits > 100);
}

// The beam's angular extent (core/physics/beam.h), which the cone of the single term,
// the tube radii and Psi-single's lobe cap all take from one place: the
// intensity there is e^-c (cone_angle) and e^-1/2 (sigma_angle) of the peak.
TEST_CASE("beam: cone_angle and sigma_angle are where the lobe falls by e^-c and e^-1/2", "[render][beam]") {
  for (double B : {1e-8, 1e-4, 0.005, 0.1}) {
    const BeamLight b({0, 0, 0}, {0, 0, 1}, B, 2.0);
    const double peak = b.intensity_theta(0);
    for (double c : {0.5, 1.0, 25.0, std::log(1e10)}) {
      const double th = b.cone_angle(c);
      if (th >= kPi) continue;
      CHECK(b.intensity_theta(th) / peak == Approx(std::exp(-c)).epsilon(1e-12));
    }
    CHECK(b.intensity_theta(b.sigma_angle()) / peak == Approx(std::exp(-0.5)).epsilon(1e-12));
  }
  const BeamLight pencil({0, 0, 0}, {0, 0, 1}, 0.0, 1.0);
  CHECK(pencil.cone_angle(25.0) == 0.0);
  CHECK(pencil.sigma_angle() == 0.0);
}

TEST_CASE("P_MS is normalised on the sphere for both readings", "[render][ms_phase]") {
  const Scene s = test::make(test::side_scene(4, 3));
  for (MsReading reading : {MsReading::Transport, MsReading::Literal}) {
    const MsPhase p(reading, *s.phase, s.medium.sigma_s);
    for (double l : {1e-6, 1e-3, 0.1, 1.0, 5.0, 50.0}) {
      // Panels at geometric breaks resolve lobes as narrow as 1e-4 rad.
      const auto f = [&](double th) { return 2 * kPi * std::sin(th) * p.eval(th, l); };
      double sum = 0, a = 0;
      for (double b : {1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1, 1.0, kPi}) {
        sum += integrate(f, a, b, 1e-10, 0, 4000).value;
        a = b;
      }
      INFO("reading " << to_string(reading) << " l " << l);
      CHECK(sum == Approx(1.0).epsilon(1e-4));
    }
  }
}

TEST_CASE("fast_math: atan2, exp, expm1 and erfc/2 agree with long-double libm", "[render][fast_math]") {
  Sampler rng(11, 0);
  double e_atan = 0, e_exp = 0, e_expm1 = 0, e_tail = 0;
  for (int i = 0; i < 200000; ++i) {
    // Arguments over many scales, both signs, and the range-reduction seams.
    const double scale = std::pow(10.0, -12 + 14 * rng.next());
    const double y = scale * rng.next(), x = scale * (2 * rng.next() - 1);
    const long double ref_a = std::atan2(static_cast<long double>(y), static_cast<long double>(x));
    e_atan = std::max(e_atan, static_cast<double>(std::abs((angle_atan2(y, x) - ref_a) / ref_a)));
    const long double ref_s = std::atan2(static_cast<long double>(-y), static_cast<long double>(x));
    if (y > 0) e_atan = std::max(e_atan, static_cast<double>(std::abs((fast_atan2(-y, x) - ref_s) / ref_s)));
    const double xe = (2 * rng.next() - 1) * (i % 3 == 0 ? 700.0 : i % 3 == 1 ? 2.0 : 1e-6);
    const long double ref_e = std::exp(static_cast<long double>(xe));
    e_exp = std::max(e_exp, static_cast<double>(std::abs((fast_exp(xe) - ref_e) / ref_e)));
    const long double ref_m = std::expm1(static_cast<long double>(xe));
    if (ref_m != 0) e_expm1 = std::max(e_expm1, static_cast<double>(std::abs((fast_expm1(xe) - ref_m) / ref_m)));
    const double xt = 9.0 * rng.next();
    const long double ref_t = 0.5L * std::erfc(static_cast<long double>(xt));
    e_tail = std::max(e_tail, static_cast<double>(std::abs((gauss_tail()(xt) - ref_t) / ref_t)));
  }
  INFO("max relative errors: atan2 " << e_atan << ", exp " << e_exp << ", expm1 " << e_expm1 << ", erfc/2 " << e_tail);
  CHECK(e_atan < 1e-15);
  CHECK(e_exp < 1e-15);
  CHECK(e_expm1 < 2e-15);
  CHECK(e_tail < 1e-13);
  // Special values as std::atan2 / std::exp give them.
  CHECK(angle_atan2(0.0, 0.0) == 0.0);
  CHECK(angle_atan2(0.0, -1.0) == Approx(kPi));
  CHECK(angle_atan2(1.0, 0.0) == Approx(0.5 * kPi));
  CHECK(fast_exp(-800.0) == 0.0);
  CHECK(std::isinf(fast_exp(800.0)));
  CHECK(std::isnan(fast_exp(std::nan(""))));
}
