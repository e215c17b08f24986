// The proposed march's AVX2 kernels (render/ms_kernel.h) against the scalar
// code they replace: their exp, atan2 and tan against long-double libm over the
// ranges the march uses, both terms per view ray against the scalar
// ProposedBeam (both terms), whole images against make_proposed_method(false), and the
// image bit for bit across thread counts. Skipped where the CPU has no AVX2 + FMA.
#include <catch2/catch.hpp>

#include "core/util/parallel.h"
#include "core/util/rng.h"
#include "render/fast_math.h"
#include "render/ms_kernel.h"
#include "render/proposed_beam.h"
#include "render/render_methods.h"
#include "render_test_scenes.h"

using namespace bs;
using namespace bs::nb;

namespace {

bool have_kernel() {
  if (!cpu_has_avx2_fma()) WARN("no AVX2 + FMA on this CPU (or not built): the vector kernel is not tested");
  return cpu_has_avx2_fma();
}

RunResult run_proposed(bool vector, const Scene& s, uint64_t steps) {
  return make_proposed_method(vector)->run(s, test::quiet(steps));
}

}  // namespace

TEST_CASE("vector kernel: exp, atan2 and tan agree with long-double libm to 1e-15 relative", "[render][vector][fast_math]") {
  if (!have_kernel()) return;
  // exp over x in [-708, 0] (every exponent the march takes is <= 0), on
  // several scales and at the range-reduction seams x = k ln2 / 256.
  constexpr int n = 1 << 16;
  std::vector<double> x(n), y(n), yy(n), out(n);
  Sampler rng(3, 0);
  for (int i = 0; i < n; ++i) {
    const int kind = i % 4;
    x[i] = kind == 0   ? -708.0 * rng.next()
           : kind == 1 ? -2.0 * rng.next()
           : kind == 2 ? -1e-6 * rng.next()
                       : -(std::floor(2000 * rng.next()) + 0.5) * std::numbers::ln2 / 128;
  }
  exp_avx2(x.data(), out.data(), n);
  double e_exp = 0;
  for (int i = 0; i < n; ++i) {
    const long double ref = std::exp(static_cast<long double>(x[i]));
    e_exp = std::max(e_exp, static_cast<double>(std::abs((out[i] - ref) / ref)));
  }
  // atan2(y, x), y >= 0, x of either sign, over many scales (the P_MS angle
  // takes |v x d| and -v.d of any size).
  for (int i = 0; i < n; ++i) {
    const double scale = std::pow(10.0, -12 + 14 * rng.next());
    yy[i] = scale * rng.next();
    y[i] = scale * (2 * rng.next() - 1);
  }
  angle_atan2_avx2(yy.data(), y.data(), out.data(), n);
  double e_atan = 0;
  for (int i = 0; i < n; ++i) {
    const long double ref = std::atan2(static_cast<long double>(yy[i]), static_cast<long double>(y[i]));
    if (ref != 0) e_atan = std::max(e_atan, static_cast<double>(std::abs((out[i] - ref) / ref)));
  }
  // tan over |x| < pi/2 (the equiangular angles of the single term).
  for (int i = 0; i < n; ++i) y[i] = (2 * rng.next() - 1) * (i % 2 ? 1.5707963 : 1e-3);
  tan_avx2(y.data(), out.data(), n);
  double e_tan = 0;
  for (int i = 0; i < n; ++i) {
    const long double ref = std::tan(static_cast<long double>(y[i]));
    if (ref != 0) e_tan = std::max(e_tan, static_cast<double>(std::abs((out[i] - ref) / ref)));
  }
  INFO("max relative error: exp " << e_exp << ", atan2 " << e_atan << ", tan " << e_tan);
  CHECK(e_exp < 1e-15);  // the brief asks <= 1e-6; measured 2.0e-16, 2.7e-16
  CHECK(e_atan < 1e-15);
  CHECK(e_tan < 1e-15);
  // Special values: 0 and pi for y = 0, 0 below the cut-off.
  const double ys[4] = {0, 0, 1, 0}, xs[4] = {0, -1, 0, -0.0};
  double a[4];
  angle_atan2_avx2(ys, xs, a, 4);
  CHECK(a[0] == 0.0);
  CHECK(a[1] == Approx(kPi));
  CHECK(a[2] == Approx(0.5 * kPi));
  CHECK(a[3] == Approx(kPi));
  const double xt[4] = {-709, -800, -1e300, 0};
  double e[4];
  exp_avx2(xt, e, 4);
  CHECK(e[0] == 0.0);
  CHECK(e[1] == 0.0);
  CHECK(e[2] == 0.0);
  CHECK(e[3] == 1.0);
}

TEST_CASE("vector kernel: asinh agrees with long-double libm to 1e-15 relative", "[render][vector][fast_math]") {
  if (!have_kernel()) return;
  // Both signs over 24 decades (the march's (t - t_c) / a and the closed-form
  // part's argument), and at the seams: |x| = 2^-28, 2^28 and where
  // |x| + x^2 / (1 + sqrt(1 + x^2)) = sqrt(2) - 1 (log1p's reduction starts).
  constexpr int n = 1 << 16;
  std::vector<double> x(n), out(n);
  Sampler rng(5, 0);
  const double seams[3] = {0x1p-28, 0x1p28, 0.35355339059327376};  // the last: asinh(x) = log(sqrt 2)
  for (int i = 0; i < n; ++i) {
    const double sgn = rng.next() < 0.5 ? -1.0 : 1.0;
    x[i] = i % 4 ? sgn * std::pow(10.0, -12 + 24 * rng.next()) : sgn * seams[i / 4 % 3] * (1 + 1e-9 * (2 * rng.next() - 1));
  }
  asinh_avx2(x.data(), out.data(), n);
  double e_asinh = 0;
  for (int i = 0; i < n; ++i) {
    const long double ref = std::asinh(static_cast<long double>(x[i]));
    e_asinh = std::max(e_asinh, static_cast<double>(std::abs((out[i] - ref) / ref)));
  }
  INFO("max relative error: asinh " << e_asinh);
  CHECK(e_asinh < 1e-15);
  const double xs[4] = {0.0, -0.0, 1e-300, -0x1p1000};
  double a[4];
  asinh_avx2(xs, a, 4);
  CHECK(a[0] == 0.0);
  CHECK(std::signbit(a[1]));
  CHECK(a[2] == 1e-300);
  CHECK(a[3] == Approx(static_cast<double>(std::asinh(-0x1p1000L))).epsilon(1e-15));
}

TEST_CASE("vector kernel: the Psi and single terms per view ray equal the scalar march to 1e-12", "[render][vector]") {
  if (!have_kernel()) return;
  // Tube off: rays far from the axis reach the lanes the kernel hands back
  // to the scalar code (x beyond the erfc table); several budgets (one and
  // several panels, odd node counts).
  for (const std::string tube : {"true", "false"}) {
    for (int steps : {3, 8, 17, 64}) {
      const Scene s = test::make(test::side_scene(40, 30), {"narrowbeam.march=adaptive", "narrowbeam.tube=" + tube});
      RenderOptions ov = render_options(s, test::quiet(static_cast<uint64_t>(steps))), os = ov;
      os.vector = false;
      const Geometry geo;
      const ProposedBeam bv(s, geo, 0, ov), bsc(s, geo, 0, os);
      const Camera& cam = s.require_camera();
      double peak = 0, worst = 0, speak = 0, sworst = 0;
      std::vector<double> a, b, sa, sb;
      for (int y = 0; y < cam.height(); ++y)
        for (int x = 0; x < cam.width(); ++x) {
          const ViewRay v = view_ray(cam, geo, x, y);
          const ProposedBeam::Result ra = bv.render(v.ray, v.t_end), rb = bsc.render(v.ray, v.t_end);
          a.push_back(ra.multiple);
          b.push_back(rb.multiple);
          peak = std::max(peak, std::abs(b.back()));
          sa.push_back(ra.single);
          sb.push_back(rb.single);
          speak = std::max(speak, std::abs(sb.back()));
        }
      // Each node's value differs by a few ulp (FMA, the vector exp and
      // atan2); the sum subtracts the 1/r part, so the bound is relative to
      // the pixel plus 1e-6 of the peak, not to the pixel alone.
      for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]) / (std::abs(b[i]) + 1e-6 * peak));
      for (size_t i = 0; i < sa.size(); ++i)
        sworst = std::max(sworst, std::abs(sa[i] - sb[i]) / (std::abs(sb[i]) + 1e-6 * speak));
      INFO("tube " << tube << ", steps " << steps << ": worst |vector - scalar| / (|scalar| + 1e-6 peak) = " << worst
                   << " (Psi term), " << sworst << " (single term)");
      CHECK(peak > 0);
      CHECK(speak > 0);
      CHECK(worst < 1e-12);
      CHECK(sworst < 1e-12);
    }
  }
}

TEST_CASE("vector kernel: images as the scalar path's to float rounding, and bit for bit for any thread count",
          "[render][vector][determinism]") {
  const Scene s = test::make(test::side_scene(64, 48), {"narrowbeam.march=adaptive"});
  RunResult scalar = run_proposed(false, s, 8), one, two;
  {
    ThreadLimit limit(1);
    one = run_proposed(true, s, 8);
  }
  {
    ThreadLimit limit(2);
    two = run_proposed(true, s, 8);
  }
  for (const std::string c : {"medium", "single", "multiple", "tube_fraction"}) {
    INFO("channel " << c);
    CHECK(one.out.channel(c) == two.out.channel(c));
    const auto& v = one.out.channel(c);
    const auto& w = scalar.out.channel(c);
    REQUIRE(v.size() == w.size());
    double worst = 0, peak = 0;
    for (float f : w) peak = std::max(peak, static_cast<double>(std::abs(f)));
    for (size_t i = 0; i < v.size(); ++i) worst = std::max(worst, std::abs(static_cast<double>(v[i]) - w[i]) / (std::abs(w[i]) + 1e-6 * peak));
    INFO("worst |vector - scalar| / (|scalar| + 1e-6 peak) = " << worst);
    CHECK(worst <= 2.5e-7);  // at most about two float ulp
  }
}
