// Density tables at the documented size limit (1e5 knots, core/scene/scene.cpp):
// column, inversion and maximum on random segments against a brute-force
// O(knots) reference written here in long double, which sums every piece of
// the table that the segment overlaps. Issue 16 item 11: each query used to
// visit every knot (and sort the crossings); the test asserts the answers, the
// speed-up is measured outside the test suite (no timed tests).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/physics/density.h"

using namespace bs;

namespace {

using LD = long double;

struct Table {
  std::vector<double> h, rho;
};

// n knots with random spacing; jumps: every 97th piece is 1e-6 long and
// climbs (or falls) by up to 1e6, and there are runs of zero density.
Table random_table(size_t n, bool jumps, uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> gap(0.1, 1.9), val(0.5, 2.0);
  Table t;
  double h = -1000.0;
  for (size_t k = 0; k < n; ++k) {
    t.h.push_back(h);
    double r = val(g);
    if (jumps && k % 97 == 50) r *= 1e6;
    if (jumps && (k / 1000) % 7 == 3) r = 0.0;  // a zero layer, 1000 knots thick
    t.rho.push_back(r);
    h += (jumps && k % 97 == 49) ? 1e-6 : gap(g);
  }
  return t;
}

DensityProfile profile(const Table& t) {
  DensityProfile d;
  d.kind = DensityProfile::Kind::Table;
  d.knot_h = t.h;
  d.knot_rho = t.rho;
  return d;
}

// rho of the table at x, with the constant extension beyond the end knots.
LD ref_rho(const Table& t, LD x) {
  const size_t n = t.h.size();
  if (x <= t.h[0]) return t.rho[0];
  if (x >= t.h[n - 1]) return t.rho[n - 1];
  for (size_t j = 0; j + 1 < n; ++j)
    if (x <= t.h[j + 1]) return t.rho[j] + (LD(t.rho[j + 1]) - t.rho[j]) * (x - t.h[j]) / (LD(t.h[j + 1]) - t.h[j]);
  return t.rho[n - 1];
}

// int_a^b rho dh for a <= b (finite), every piece visited.
LD ref_integral(const Table& t, LD a, LD b) {
  const size_t n = t.h.size();
  LD sum = 0;
  if (a < t.h[0]) {
    const LD e = std::min<LD>(b, t.h[0]);
    sum += t.rho[0] * (e - a);
    a = e;
  }
  if (b > t.h[n - 1]) {
    const LD s = std::max<LD>(a, t.h[n - 1]);
    sum += t.rho[n - 1] * (b - s);
    b = s;
  }
  for (size_t j = 0; j + 1 < n && t.h[j] < b; ++j) {
    const LD x0 = std::max<LD>(a, t.h[j]), x1 = std::min<LD>(b, t.h[j + 1]);
    if (!(x1 > x0)) continue;
    const LD slope = (LD(t.rho[j + 1]) - t.rho[j]) / (LD(t.h[j + 1]) - t.h[j]);
    const LD r0 = t.rho[j] + slope * (x0 - t.h[j]), r1 = t.rho[j] + slope * (x1 - t.h[j]);
    sum += 0.5L * (r0 + r1) * (x1 - x0);
  }
  return sum;
}

// The column of the segment (h0, mu, dt) inside the slab [lo, hi].
LD ref_column(const Table& t, double h0, double mu, double dt, double lo, double hi) {
  if (mu == 0) return (h0 < lo || h0 > hi) ? 0.0L : ref_rho(t, h0) * dt;
  LD a = h0, b = LD(h0) + LD(mu) * dt;
  if (a > b) std::swap(a, b);
  a = std::max<LD>(a, lo);
  b = std::min<LD>(b, hi);
  if (!(b > a)) return 0;
  return ref_integral(t, a, b) / std::fabs(LD(mu));
}

// The t at which the column from h0 along mu reaches target (unbounded table
// whose density is > 0 everywhere: the answer exists), walking the pieces one
// by one in the direction of travel.
LD ref_invert(const Table& t, double h0, double mu, double target) {
  const size_t n = t.h.size();
  LD R = LD(target) * std::fabs(LD(mu));  // the h-integral still needed
  const int dir = mu > 0 ? 1 : -1;
  // Boundaries in the direction of travel beyond h0, each with its density.
  std::vector<std::pair<LD, LD>> ahead;
  if (dir > 0) {
    for (size_t j = 0; j < n; ++j)
      if (t.h[j] > h0) ahead.emplace_back(t.h[j], t.rho[j]);
  } else {
    for (size_t j = n; j-- > 0;)
      if (t.h[j] < h0) ahead.emplace_back(t.h[j], t.rho[j]);
  }
  // Distances travelled are summed apart from h0: h0 + y loses y's digits
  // when y is 1e-6 and h0 1e5.
  LD x = h0, rx = ref_rho(t, h0), travelled = 0;
  for (const auto& [next, rn] : ahead) {
    const LD len = std::fabs(next - x);
    const LD piece = 0.5L * (rx + rn) * len;
    if (piece < R) {
      R -= piece;
      travelled += len;
      x = next;
      rx = rn;
      continue;
    }
    const LD slope = (rn - rx) / len;  // along the direction of travel
    const LD y = 2 * R / (rx + std::sqrt(std::max<LD>(0, rx * rx + 2 * slope * R)));
    return (travelled + y) / std::fabs(LD(mu));
  }
  const LD r_end = dir > 0 ? t.rho[n - 1] : t.rho[0];
  return (travelled + R / r_end) / std::fabs(LD(mu));
}

LD ref_max(const Table& t, double h0, double mu, double dt) {
  LD a = h0, b = LD(h0) + LD(mu) * dt;
  if (a > b) std::swap(a, b);
  LD m = std::max(ref_rho(t, a), ref_rho(t, b));
  for (size_t j = 0; j < t.h.size(); ++j)
    if (t.h[j] > a && t.h[j] < b) m = std::max<LD>(m, t.rho[j]);
  return m;
}

struct Segment {
  double h0, mu, dt;
};

// Start anywhere on the table or beyond either end; direction from grazing to
// along the axis, both ways; the layer coordinate changes by 1e-2 .. 2e5.
Segment random_segment(std::mt19937_64& g) {
  std::uniform_real_distribution<double> u(0, 1);
  Segment s;
  s.h0 = -3000.0 + u(g) * 106000.0;
  s.mu = std::pow(10.0, -6.0 * u(g)) * (u(g) < 0.5 ? -1 : 1);
  s.dt = std::pow(10.0, -2.0 + 7.3 * u(g)) / std::abs(s.mu);
  return s;
}

double rel(LD a, LD b) { return static_cast<double>(std::fabs(a - b) / std::max<LD>(std::fabs(b), 1e-300L)); }

}  // namespace

TEST_CASE("1e5-knot table: column on random segments equals the piece-by-piece sum", "[medium][density_table]") {
  for (bool jumps : {false, true}) {
    const Table t = random_table(100000, jumps, jumps ? 11 : 7);
    DensityProfile d = profile(t);
    std::mt19937_64 g(jumps ? 5 : 3);
    double worst = 0;
    for (int i = 0; i < 10000; ++i) {
      const Segment s = random_segment(g);
      const LD ref = ref_column(t, s.h0, s.mu, s.dt, -kInf, kInf);
      const double got = d.column(s.h0, s.mu, s.dt);
      INFO("jumps " << jumps << " h0 " << s.h0 << " mu " << s.mu << " dt " << s.dt);
      CHECK(rel(got, ref) <= 1e-10);
      worst = std::max(worst, rel(got, ref));
    }
    WARN("worst relative error, " << (jumps ? "jumps and zero layers: " : "smooth table: ") << worst);
  }
}

TEST_CASE("1e5-knot table in a slab, and rays along the layers", "[medium][density_table]") {
  const Table t = random_table(100000, true, 13);
  DensityProfile d = profile(t);
  d.h_min = 20000.5;
  d.h_max = 70000.25;
  std::mt19937_64 g(9);
  for (int i = 0; i < 2000; ++i) {
    Segment s = random_segment(g);
    if (i % 10 == 0) s.mu = 0;  // parallel to the layers: rho(h0) dt
    const LD ref = ref_column(t, s.h0, s.mu, s.dt, d.h_min, d.h_max);
    INFO("h0 " << s.h0 << " mu " << s.mu << " dt " << s.dt);
    const double got = d.column(s.h0, s.mu, s.dt);
    if (ref == 0) CHECK(got == 0);
    else CHECK(rel(got, ref) <= 1e-10);
  }
  // To infinity: zero beyond the slab, so finite in both directions.
  CHECK(rel(d.column(30000.0, 0.5, kInf), ref_column(t, 30000.0, 0.5, 2.0 * (70000.25 - 30000.0), d.h_min, d.h_max)) <=
        1e-10);
  CHECK(rel(d.column(30000.0, -0.5, kInf), ref_column(t, 30000.0, -0.5, 2.0 * (30000.0 - 20000.5), d.h_min, d.h_max)) <=
        1e-10);
}

TEST_CASE("1e5-knot table: free-flight inversion on random segments", "[medium][density_table]") {
  const Table t = random_table(100000, false, 17);
  const DensityProfile d = profile(t);
  std::mt19937_64 g(21);
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {
    const Segment s = random_segment(g);
    // A target somewhere along the segment (or past its end).
    const double target = static_cast<double>(ref_column(t, s.h0, s.mu, s.dt, -kInf, kInf)) *
                          std::uniform_real_distribution<double>(0.0, 1.2)(g);
    if (!(target > 0)) continue;
    const LD ref = ref_invert(t, s.h0, s.mu, target);
    const double got = d.invert_column(s.h0, s.mu, target);
    INFO("h0 " << s.h0 << " mu " << s.mu << " target " << target);
    CHECK(rel(got, ref) <= 1e-10);
    worst = std::max(worst, rel(got, ref));
  }
  WARN("worst relative error of the inversion: " << worst);
  // Beyond the table the density stays constant: the inversion never escapes.
  CHECK(std::isfinite(d.invert_column(0.0, 1.0, 1e9)));
  CHECK(std::isfinite(d.invert_column(0.0, -1.0, 1e9)));
}

TEST_CASE("1e5-knot table: largest density on random segments", "[medium][density_table]") {
  const Table t = random_table(100000, true, 23);
  const DensityProfile d = profile(t);
  std::mt19937_64 g(25);
  for (int i = 0; i < 2000; ++i) {
    const Segment s = random_segment(g);
    INFO("h0 " << s.h0 << " mu " << s.mu << " dt " << s.dt);
    CHECK(rel(d.max_rho(s.h0, s.mu, s.dt), ref_max(t, s.h0, s.mu, s.dt)) <= 1e-10);
  }
}
