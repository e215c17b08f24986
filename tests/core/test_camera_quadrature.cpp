// Camera raster conventions and pixel solid angles; quadrature self-tests.
#include <catch2/catch.hpp>

#include "core/scene/camera.h"
#include "core/util/error.h"
#include "core/util/quadrature.h"
#include "core/util/rng.h"

using namespace bs;

namespace {

// Solid angle of the triangle (a, b, c) of unit directions (Van Oosterom and Strackee 1983).
double triangle_solid_angle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double num = dot(a, cross(b, c));
  const double den = 1 + dot(a, b) + dot(b, c) + dot(c, a);
  return 2 * std::atan2(std::abs(num), den);
}

double pixel_solid_angle(const Camera& cam, int i, int j) {
  const Vec3 a = cam.generate_ray(i, j).d, b = cam.generate_ray(i + 1, j).d, c = cam.generate_ray(i + 1, j + 1).d,
             d = cam.generate_ray(i, j + 1).d;
  return triangle_solid_angle(a, b, c) + triangle_solid_angle(a, c, d);
}

}  // namespace

TEST_CASE("camera: project(generate_ray(...)) round trip and raster orientation", "[camera]") {
  const Vec3 up(0.1, 1, 0.2);
  const Camera cam({1, 2, 3}, {-2, 0.5, -1}, up, 47.0, 320, 200);
  CHECK(cam.width() == 320);
  CHECK(cam.height() == 200);
  int bad = 0;
  for (uint64_t k = 0; k < 20000; ++k) {
    Sampler s(5, k);
    const double px = 320 * s.next(), py = 200 * s.next(), t = 0.01 + 100 * s.next();
    const Ray r = cam.generate_ray(px, py);
    if (std::abs(length(r.d) - 1) > 1e-14 || length(r.o - cam.position()) != 0) ++bad;
    double qx, qy;
    if (!cam.project(r.at(t), &qx, &qy) || std::abs(qx - px) > 1e-9 || std::abs(qy - py) > 1e-9) ++bad;
  }
  CHECK(bad == 0);
  // The image centre looks along forward(); the top row looks up, pixel (0, *) left.
  const Vec3 f = cam.forward();
  CHECK(length(cam.generate_ray(160, 100).d - f) < 1e-15);
  const Vec3 right = normalize(cross(f, up));
  const Vec3 true_up = cross(right, f);
  CHECK(dot(cam.generate_ray(160, 0).d, true_up) > 0);
  CHECK(dot(cam.generate_ray(160, 200).d, true_up) < 0);
  CHECK(dot(cam.generate_ray(0, 100).d, right) < 0);
  CHECK(dot(cam.generate_ray(320, 100).d, right) > 0);
  // The vertical field of view spans the image height.
  CHECK(angle_between(cam.generate_ray(160, 0).d, cam.generate_ray(160, 200).d) * 180 / kPi ==
        Approx(47.0).epsilon(1e-12));
  double px, py;
  CHECK_FALSE(cam.project(cam.position() - f, &px, &py));        // behind
  CHECK_FALSE(cam.project(cam.generate_ray(-1, 50).at(3), &px, &py));  // outside the image
}

TEST_CASE("camera: pixel_area() cos^3 integrates to each pixel's solid angle", "[camera]") {
  const Camera cam({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90.0, 16, 12);
  double total = 0;
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 16; ++i) {
      const double omega = pixel_solid_angle(cam, i, j);
      total += omega;
      // int over the pixel of cos^3(theta) dA / pixel_area, with dA = pixel_area dpx dpy.
      auto row = [&](double y) {
        return integrate(
                   [&](double x) {
                     const double c = dot(cam.generate_ray(x, y).d, cam.forward());
                     return c * c * c;
                   },
                   i, i + 1, 1e-13)
            .value;
      };
      const double q = cam.pixel_area() * integrate(row, j, j + 1, 1e-12).value;
      INFO("pixel " << i << "," << j);
      CHECK(q == Approx(omega).epsilon(1e-9));
    }
  // All pixels together: the rectangular pyramid 4 asin(sin(a/2) sin(b/2)).
  const double b = 90.0 * kPi / 180, a = 2 * std::atan(std::tan(b / 2) * 16.0 / 12.0);
  CHECK(total == Approx(4 * std::asin(std::sin(a / 2) * std::sin(b / 2))).epsilon(1e-12));
  // Small pixels: solid angle -> pixel_area * cos^3 at the pixel centre.
  const Camera fine({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 30.0, 1000, 800);
  for (auto [i, j] : {std::pair{500, 400}, {3, 7}, {990, 790}}) {
    const double c = dot(fine.generate_ray(i + 0.5, j + 0.5).d, fine.forward());
    CHECK(pixel_solid_angle(fine, i, j) == Approx(fine.pixel_area() * c * c * c).epsilon(1e-6));
  }
}

TEST_CASE("camera refuses a degenerate view", "[camera]") {
  CHECK_THROWS_AS(Camera({0, 0, 0}, {0, 0, 0}, {0, 1, 0}, 45, 8, 8), InputError);
  CHECK_THROWS_AS(Camera({0, 0, 0}, {0, 1, 0}, {0, 1, 0}, 45, 8, 8), InputError);
}

TEST_CASE("quadrature: Gauss-Kronrod exactness, smooth, peaked and singular integrands", "[quadrature]") {
  // GK15 is exact for polynomials of degree 22 on one panel.
  const auto p22 = integrate([](double x) { return 23 * std::pow(x, 22); }, 0, 1, 1e-15, 0, 1);
  CHECK(p22.value == Approx(1.0).epsilon(1e-14));
  CHECK(p22.evaluations == 15);
  CHECK(integrate([](double x) { return std::sin(x); }, 0, kPi).value == Approx(2.0).epsilon(1e-13));
  CHECK(integrate([](double x) { return std::exp(x); }, 0, 1).value == Approx(std::expm1(1.0)).epsilon(1e-13));
  // Reversed bounds give the negative, empty interval zero.
  CHECK(integrate([](double x) { return x; }, 1, 0).value == Approx(-0.5).epsilon(1e-14));
  CHECK(integrate([](double x) { return x; }, 2, 2).value == 0.0);
  // Endpoint singularities (integrable) converge adaptively; the error estimate is honest.
  const auto sq = integrate([](double x) { return std::sqrt(x); }, 0, 1, 1e-12);
  CHECK(sq.value == Approx(2.0 / 3).epsilon(1e-11));
  CHECK(std::abs(sq.value - 2.0 / 3) <= std::max(sq.error, 1e-15));
  const auto inv = integrate([](double x) { return 1 / std::sqrt(x); }, 0, 1, 1e-10, 0, 20000);
  CHECK(inv.value == Approx(2.0).epsilon(1e-8));
  // A narrow peak inside the interval (found because the first panel sees it).
  const double w = 1e-3;
  const auto pk = integrate([&](double x) { return std::exp(-0.5 * (x - 0.3) * (x - 0.3) / (w * w)); }, 0, 1, 1e-12);
  CHECK(pk.value == Approx(w * std::sqrt(2 * kPi)).epsilon(1e-10));
  // Oscillatory.
  CHECK(integrate([](double x) { return std::cos(50 * x); }, 0, 1, 1e-12).value ==
        Approx(std::sin(50.0) / 50).epsilon(1e-10));
  // max_panels stops the refinement and the error estimate says so.
  const auto capped = integrate([](double x) { return 1 / std::sqrt(x); }, 0, 1, 1e-14, 0, 3);
  CHECK(capped.error > 1e-14 * capped.value);
}

TEST_CASE("quadrature: Gauss-Legendre nodes and weights", "[quadrature]") {
  for (int n : {1, 2, 5, 16, 33, 64}) {
    const double *x, *w;
    gauss_legendre(n, &x, &w);
    INFO("n = " << n);
    double sw = 0;
    for (int i = 0; i < n; ++i) {
      sw += w[i];
      CHECK(std::abs(x[i]) < 1.0);
      CHECK(w[i] > 0);
    }
    CHECK(sw == Approx(2.0).epsilon(1e-14));
    // Exact for polynomials up to degree 2n - 1: int_{-1}^{1} x^k = 2/(k+1) for even k.
    for (int k = 0; k <= 2 * n - 1; k += 2) {
      double s = 0;
      for (int i = 0; i < n; ++i) s += w[i] * std::pow(x[i], k);
      CHECK(s == Approx(2.0 / (k + 1)).epsilon(1e-12));
    }
    const double *x2, *w2;
    gauss_legendre(n, &x2, &w2);  // cached: same storage
    CHECK(x2 == x);
  }
}
