// Surface scenes with known answers (vacuum: density 0).
//  - Shadowed vs unshadowed: a diffuse floor lit by a beam, a black box in
//    between. No interreflection is possible, so every pixel is exactly the
//    direct term (albedo/pi) I(w) cos / d^2 averaged over its footprint, or 0
//    in the shadow and on the box.
//  - Furnace-like enclosure: a beam at the centre of a diffuse sphere of
//    albedo a. On a sphere every patch sees every other with form factor
//    dA / (4 pi R^2), so the radiosity is B(x) = a E_d(x) + a^2 <E_d> / (1 - a)
//    with <E_d> = power / (4 pi R^2): all bounces, exact, for any beam profile.
#include <catch2/catch.hpp>

#include <array>
#include <filesystem>
#include <fstream>
#include <map>

#include "core/util/quadrature.h"
#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;
using nlohmann::json;

namespace {

const json kVacuum = {{"sigma_t", 1.0}, {"albedo", 0.5}, {"density", {{"type", "constant"}, {"rho", 0.0}}}};

// Slab test against an axis-aligned box; the hit distance or +inf.
double hit_box(const Ray& r, const Vec3& lo, const Vec3& hi, double tmax) {
  double t0 = 0, t1 = tmax;
  for (int k = 0; k < 3; ++k) {
    const double inv = 1.0 / r.d[k];
    double a = (lo[k] - r.o[k]) * inv, b = (hi[k] - r.o[k]) * inv;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return kInf;
  }
  return t0;
}

// Pixel means by an 8 x 8 Gauss-Legendre rule of f(ray); `cls` classifies each
// node so that pixels straddling a discontinuity can be left out.
template <class F, class C>
void pixel_reference(const Camera& cam, F&& f, C&& cls, std::vector<double>& ref, std::vector<bool>& clean) {
  const double* x;
  const double* w;
  gauss_legendre(8, &x, &w);
  ref.assign(static_cast<size_t>(cam.width()) * cam.height(), 0.0);
  clean.assign(ref.size(), true);
  for (int j = 0; j < cam.height(); ++j)
    for (int i = 0; i < cam.width(); ++i) {
      const size_t p = static_cast<size_t>(j) * cam.width() + i;
      int first = -1;
      for (int a = 0; a < 8; ++a)
        for (int b = 0; b < 8; ++b) {
          const Ray r = cam.generate_ray(i + 0.5 + 0.5 * x[a], j + 0.5 + 0.5 * x[b]);
          ref[p] += 0.25 * w[a] * w[b] * f(r);
          const int c = cls(r);
          if (first < 0) first = c;
          if (c != first) clean[p] = false;
        }
    }
}

}  // namespace

TEST_CASE("shadowed and unshadowed floor points", "[pathtracer][surface]") {
  const Vec3 lp{0.2, 2.0, 0.1}, lo{-0.5, 0.5, -0.5}, hi{0.5, 0.7, 0.5};
  const json j = {{"medium", kVacuum},
                  {"phase", {{"type", "isotropic"}}},
                  {"beams", json::array({{{"position", {lp.x, lp.y, lp.z}}, {"direction", {0.1, -1, 0}}, {"B_l", 0.4}, {"power", 3.0}}})},
                  {"geometry", json::array({{{"type", "plane"}, {"point", {0, -1, 0}}, {"normal", {0, 1, 0}}, {"albedo", 0.7}},
                                            {{"type", "box"}, {"min", {lo.x, lo.y, lo.z}}, {"max", {hi.x, hi.y, hi.z}}, {"albedo", 0.0}}})},
                  {"camera", {{"position", {0, 3, 4}}, {"look_at", {0, -1, 0}}, {"up", {0, 1, 0}}, {"fov_deg", 55}, {"width", 24}, {"height", 18}}}};
  const Scene sc = ptt::scene_from(j);
  const BeamLight& b = sc.beams[0];
  // Classes: 0 box seen, 1 floor lit, 2 floor in shadow, 3 sky.
  auto cls = [&](const Ray& r) {
    const double t_floor = r.d.y < 0 ? (-1 - r.o.y) / r.d.y : kInf;
    if (hit_box(r, lo, hi, t_floor) < t_floor) return 0;
    if (!std::isfinite(t_floor)) return 3;
    const Vec3 x = r.at(t_floor);
    const Vec3 to_l = lp - x;
    return hit_box(Ray{x, normalize(to_l)}, lo, hi, length(to_l)) < kInf ? 2 : 1;
  };
  auto f = [&](const Ray& r) {
    if (cls(r) != 1) return 0.0;
    const Vec3 x = r.at((-1 - r.o.y) / r.d.y);
    const Vec3 w = x - lp;
    const double d = length(w);
    return 0.7 / kPi * (-w.y / d) * b.intensity(w / d) / (d * d);
  };
  std::vector<double> ref;
  std::vector<bool> clean;
  pixel_reference(*sc.camera, f, cls, ref, clean);
  const RunResult r = ptt::render(sc, PathTracerOptions{}, 256);
  const auto est = ptt::chan(r.out, "total"), se = ptt::se_of(r.out, "total");
  std::vector<double> e2, s2, r2;
  int lit = 0, dark = 0;
  for (size_t p = 0; p < ref.size(); ++p) {
    if (!clean[p]) continue;
    e2.push_back(est[p]);
    s2.push_back(se[p]);
    r2.push_back(ref[p]);
    (ref[p] > 0 ? lit : dark)++;
  }
  REQUIRE(lit > 20);
  REQUIRE(dark > 10);  // shadow and box pixels must be exactly 0 (zero se: exact match required)
  const auto z = bs::test::z_test(e2, s2, r2, {}, 1e-3, 0.0);
  INFO(z.message);
  CHECK(z.pass);
  CHECK(ptt::chan(r.out, "surface") == est);
  for (double v : ptt::chan(r.out, "multiple")) CHECK(v == 0.0);
}

namespace {

std::string write_icosphere(double R, int subdiv, const std::string& path) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                       {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                       {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& p : v) p = normalize(p);
  for (int s = 0; s < subdiv; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto m = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(normalize(v[a] + v[b]));
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (const auto& tri : f) {
      const int a = m(tri[0], tri[1]), b = m(tri[1], tri[2]), c = m(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f = g;
  }
  std::ofstream o(path);
  for (const auto& p : v) o << "v " << R * p.x << " " << R * p.y << " " << R * p.z << "\n";
  for (const auto& tri : f) o << "f " << tri[0] + 1 << " " << tri[1] + 1 << " " << tri[2] + 1 << "\n";
  return path;
}

}  // namespace

TEST_CASE("beam inside a diffuse sphere: all bounces against the radiosity identity", "[pathtracer][surface]") {
  const double R = 2.0, a = 0.6, power = 2.0;
  const std::string obj = write_icosphere(R, 5, std::string(BS_BINARY_DIR) + "/pt_icosphere.obj");
  const json j = {{"medium", kVacuum},
                  {"phase", {{"type", "isotropic"}}},
                  {"beams", json::array({{{"position", {0, 0, 0}}, {"direction", {0.3, 0.2, -1}}, {"B_l", 0.3}, {"power", power}}})},
                  {"geometry", json::array({{{"type", "obj"}, {"file", obj}, {"albedo", a}}})},
                  {"camera", {{"position", {0.2, 0.3, 0.5}}, {"look_at", {0, 0, -2}}, {"up", {0, 1, 0}}, {"fov_deg", 90}, {"width", 12}, {"height", 9}}}};
  const Scene sc = ptt::scene_from(j);
  const BeamLight& b = sc.beams[0];
  const double E_mean = power / (4 * kPi * R * R);
  auto f = [&](const Ray& r) {
    // Exact sphere hit; the mesh (20480 faces) deviates from it by < 1e-3 R.
    const double bq = dot(r.o, r.d), c = dot(r.o, r.o) - R * R;
    const Vec3 x = r.at(-bq + std::sqrt(bq * bq - c));
    const double d = length(x);
    const double E_d = b.intensity(x / d) * 1.0 / (d * d);  // normal incidence at the centre
    return (a * E_d + a * a * E_mean / (1 - a)) / kPi;
  };
  std::vector<double> ref;
  std::vector<bool> clean;
  pixel_reference(*sc.camera, f, [](const Ray&) { return 0; }, ref, clean);
  PathTracerOptions o;
  o.rr_depth = 2;
  const RunResult r = ptt::render(sc, o, 512);
  const auto est = ptt::chan(r.out, "total"), se = ptt::se_of(r.out, "total");
  const auto z = bs::test::z_test(est, se, ref, {}, 1e-3);
  INFO(z.message);
  CHECK(z.pass);
  // Image sum: 1/sqrt(pixels) of the noise, plus 0.3% for the tessellation.
  double s = 0, sr = 0, v = 0;
  for (size_t p = 0; p < est.size(); ++p) s += est[p], sr += ref[p], v += se[p] * se[p];
  INFO("sum " << s << " vs " << sr << " +- " << std::sqrt(v));
  CHECK(std::abs(s - sr) < 4 * std::sqrt(v) + 3e-3 * sr);
  CHECK(std::sqrt(v) < 0.01 * sr);  // sensitive enough to see a missing bounce (a^2 / (1-a) term is > half)
  std::filesystem::remove(obj);
}
