// The joins' group roulette (join_thinning.h group_bound, bidir_connect.cpp):
// a group of a subpath's vertices inside a sphere is dropped whole with
// probability 1 - Q, and a vertex of a kept group is then kept with
// probability q / Q. Each vertex is kept with probability q, as without
// groups, only if Q >= q for every point of the sphere. Tested: for random
// spheres, camera vertices and directions, and points on and in the sphere
// (the surface is where the bound is tight), the probability that a vertex's
// own roulette keeps it at the most favourable light-side angle (c2 = 1,
// found by bisection over u as in test_join_range.cpp) never exceeds Q, with
// and without the distance factor; and the bound culls (Q < 1 for most
// spheres off the camera direction), so that the test is not vacuous. The
// images' agreement with groups on is test_join_range.cpp's (the pool's
// joins go through the groups).
#include <catch2/catch.hpp>

#include <cmath>

#include "core/physics/phase.h"
#include "core/util/rng.h"
#include "pathtracer/join_thinning.h"

using namespace bs;
using namespace bs::pt;

namespace {

// The u below which the roulette of a join with cosines c1, c2 at distance t keeps it.
double keep_edge(const JoinThinning& th, float c1, float c2, float t) {
  auto kept = [&](double u) {
    return (th.range_on() ? th.roulette(c1, c2, t, t * t, u) : th.roulette(c1, c2, u)) > 0;
  };
  if (!kept(0.0)) return 0.0;
  double lo = 0, hi = 1;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    (kept(mid) ? lo : hi) = mid;
  }
  return kept(hi) ? 1.0 : hi;
}

Vec3 unit(Sampler& s) {
  const double z = 2 * s.next() - 1, phi = 2 * 3.141592653589793 * s.next(), r = std::sqrt(std::max(0.0, 1 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

}  // namespace

TEST_CASE("join groups: the sphere's bound holds every point's keep probability", "[pathtracer]") {
  for (double B : {0.05, 0.3}) {
    const auto ph = make_gaussian_phase(B);
    for (double sigma : {-1.0, 0.0, 1.0}) {  // -1: no distance factor
      JoinThinning th(*ph, 0.01);
      if (sigma >= 0) th.set_range(2.0, sigma);
      Sampler s(11, static_cast<uint64_t>(B * 100), static_cast<uint64_t>(sigma + 2));
      int culled = 0, spheres = 0;
      double worst = 0;  // the largest q / Q seen
      for (int k = 0; k < 4000; ++k) {
        // A camera vertex x heading along cw, a sphere at distance 0.5 - 8
        // in a direction near cw (half of them within 0.5 rad, where the
        // bound is tight) of radius 0.05 - 3.
        const Vec3 x = 5.0 * unit(s), cw = unit(s);
        const Vec3 toward = k % 2 ? normalize(cw + 0.5 * s.next() * unit(s)) : unit(s);
        const double dist = 0.5 + 7.5 * s.next(), r = 0.05 + 2.95 * s.next() * s.next();
        const Vec3 c = x + dist * toward;
        const float cx[3] = {float(x.x), float(x.y), float(x.z)}, cwf[3] = {float(cw.x), float(cw.y), float(cw.z)};
        const float g[4] = {float(c.x), float(c.y), float(c.z), float(r)};
        const double Q = th.group_bound(cx, cwf, g);
        ++spheres;
        if (Q < 1) ++culled;
        for (int p = 0; p < 24; ++p) {
          // Points on the surface (p even: the tangent ring toward cw when p % 4 == 0) and inside.
          Vec3 y;
          if (p % 4 == 0) {
            // The point of the sphere nearest in angle to the ray x + t cw.
            const Vec3 a = c - x;
            const Vec3 perp = cw - dot(cw, normalize(a)) * normalize(a);
            const double lp = length(perp);
            y = lp > 1e-12 ? c + r * perp / lp : c + r * unit(s);
          } else {
            y = c + (p % 2 == 0 ? r : r * std::cbrt(s.next())) * unit(s);
          }
          const float dx = float(y.x) - cx[0], dy = float(y.y) - cx[1], dz = float(y.z) - cx[2];
          const float t2 = dx * dx + dy * dy + dz * dz;
          if (!(t2 > 0)) continue;
          const float inv = 1 / std::sqrt(t2), c1 = (dx * cwf[0] + dy * cwf[1] + dz * cwf[2]) * inv;
          const double q = keep_edge(th, c1, 1.0f, t2 * inv);
          if (q > 0) worst = std::max(worst, q / std::min(1.0, Q));
          INFO("B " << B << " sigma " << sigma << " sphere " << k << " point " << p << ": q " << q << " > Q " << Q);
          REQUIRE(q <= Q);
        }
      }
      INFO("B " << B << " sigma " << sigma << ": " << culled << " of " << spheres << " spheres with Q < 1");
      CHECK(culled > spheres / 40);  // spheres off the cone are bounded below 1 (160 of 4000 for the wide lobe alone)
      CHECK(worst > 0.1);           // and somewhere the bound is nearly reached: it is not loose everywhere
    }
  }
}
