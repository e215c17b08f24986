// The exact segment / annulus scoring against an independent exact algorithm:
// every crossing time of every plane and cylinder from the plain quadratic
// formula, sorted, and each sub-interval assigned by its midpoint.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "core/util/rng.h"
#include "photon_count/cyl_tally.h"

using namespace bs;
using namespace bs::pc;

namespace {

std::vector<double> reference_track(const CylGrid& g, const Vec3& p, const Vec3& d, double L) {
  std::vector<double> bins(static_cast<size_t>(g.nz) * g.nr, 0.0);
  const double t_far = std::isfinite(L) ? L : 1e6;
  std::vector<double> cuts = {0.0, t_far};
  for (int i = 0; i <= g.nz; ++i)
    if (d.z != 0) cuts.push_back((i * g.dz - p.z) / d.z);
  const double A = d.x * d.x + d.y * d.y, Bq = 2 * (p.x * d.x + p.y * d.y), C0 = p.x * p.x + p.y * p.y;
  for (int j = 1; j <= g.nr; ++j) {
    const double C = C0 - j * g.dr * j * g.dr, disc = Bq * Bq - 4 * A * C;
    if (A > 0 && disc > 0) {
      cuts.push_back((-Bq - std::sqrt(disc)) / (2 * A));
      cuts.push_back((-Bq + std::sqrt(disc)) / (2 * A));
    }
  }
  std::sort(cuts.begin(), cuts.end());
  for (size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double a = std::max(0.0, cuts[k]), b = std::min(t_far, cuts[k + 1]);
    if (!(b > a)) continue;
    const Vec3 m = p + d * (0.5 * (a + b));
    const double r = std::sqrt(m.x * m.x + m.y * m.y);
    if (m.z < 0 || m.z >= g.z_max || r >= g.r_max) continue;
    const int i = std::min(g.nz - 1, static_cast<int>(m.z / g.dz)), j = std::min(g.nr - 1, static_cast<int>(r / g.dr));
    bins[static_cast<size_t>(i) * g.nr + j] += b - a;
  }
  return bins;
}

Vec3 random_direction(Sampler& s) {
  const double c = 1 - 2 * s.next(), sn = std::sqrt(std::max(0.0, 1 - c * c)), phi = 2 * kPi * s.next();
  return {sn * std::cos(phi), sn * std::sin(phi), c};
}

PsiGrid grid(double z_max, int nz, double r_max, int nr) {
  PsiGrid g;
  g.z_max = z_max;
  g.nz = nz;
  g.r_max = r_max;
  g.nr = nr;
  return g;
}

}  // namespace

TEST_CASE("score_track equals an independent exact intersection for random pieces", "[photon_count][tally]") {
  const CylGrid g(grid(4.0, 16, 2.0, 10));
  Sampler s(7, 0, 0);
  double worst = 0;
  for (int n = 0; n < 3000; ++n) {
    const Vec3 p{6 * s.next() - 3, 6 * s.next() - 3, 7 * s.next() - 1.5};
    Vec3 d = random_direction(s);
    if (n % 10 == 0) d = Vec3{0, 0, n % 20 == 0 ? 1.0 : -1.0};  // parallel to the axis
    if (n % 10 == 1) d = normalize(Vec3{d.x, d.y, 0});             // inside one z slab
    const double L = n % 7 == 0 ? kInf : 8 * s.next();
    std::vector<double> bins(static_cast<size_t>(g.nz) * g.nr, 0.0);
    score_track(g, p, d, L, 1.0, bins.data());
    const std::vector<double> ref = reference_track(g, p, d, L);
    for (size_t b = 0; b < bins.size(); ++b) worst = std::max(worst, std::abs(bins[b] - ref[b]));
  }
  INFO("largest per-bin length difference " << worst);
  CHECK(worst < 1e-9);
}

TEST_CASE("score_track: a piece inside the grid deposits its whole length, weighted", "[photon_count][tally]") {
  const CylGrid g(grid(10.0, 100, 5.0, 100));
  Sampler s(11, 0, 0);
  for (int n = 0; n < 1000; ++n) {
    const Vec3 p{2 * s.next() - 1, 2 * s.next() - 1, 2 + 6 * s.next()};
    const Vec3 d = random_direction(s);
    const double L = 1.5 * s.next(), w = 0.25 + s.next();
    std::vector<double> bins(static_cast<size_t>(g.nz) * g.nr, 0.0);
    score_track(g, p, d, L, w, bins.data());
    double sum = 0;
    for (double b : bins) sum += b;
    REQUIRE(sum == Approx(w * L).epsilon(1e-12));
  }
}

TEST_CASE("score_track: the pencil beam on the axis fills column 0 only", "[photon_count][tally]") {
  const CylGrid g(grid(2.0, 4, 1.0, 3));
  std::vector<double> bins(12, 0.0);
  score_track(g, {0, 0, 0}, {0, 0, 1}, 1.25, 1.0, bins.data());
  const std::vector<double> expect = {0.5, 0, 0, 0.5, 0, 0, 0.25, 0, 0, 0, 0, 0};
  for (size_t b = 0; b < 12; ++b) CHECK(bins[b] == Approx(expect[b]).margin(1e-15));
}

TEST_CASE("score_planes follows the half-open crossing convention", "[photon_count][tally]") {
  const CylGrid g(grid(4.0, 4, 1.0, 2));
  Sampler s(3, 0, 0);
  for (int n = 0; n < 2000; ++n) {
    const Vec3 p{4 * s.next() - 2, 4 * s.next() - 2, 7 * s.next() - 1.5};
    const Vec3 d = random_direction(s);
    const double L = n % 5 == 0 ? kInf : 5 * s.next();
    std::vector<double> m0(5, 0.0), m2(5, 0.0);
    score_planes(g, p, d, L, 2.0, m0.data(), m2.data());
    const double zb = std::isfinite(L) ? p.z + d.z * L : (d.z > 0 ? kInf : -kInf);
    for (int i = 0; i <= 4; ++i) {
      const double zi = i * g.dz;
      const bool fwd = d.z > 0 && p.z <= zi && zi < zb, bwd = d.z < 0 && zb < zi && zi <= p.z;
      const double t = (zi - p.z) / d.z;
      const Vec3 x = p + d * t;
      const double e0 = fwd ? 2.0 : (bwd ? -2.0 : 0.0);
      REQUIRE(m0[i] == e0);
      REQUIRE(m2[i] == Approx(e0 * (x.x * x.x + x.y * x.y)).epsilon(1e-12).margin(1e-14));
    }
  }
  std::vector<double> m0(5, 0.0), m2(5, 0.0);
  score_planes(g, {0, 0, 0}, {0, 0, 1}, 2.0, 1.0, m0.data(), m2.data());  // the beam's own start counts plane 0
  CHECK(m0 == std::vector<double>{1, 1, 0, 0, 0});
}
