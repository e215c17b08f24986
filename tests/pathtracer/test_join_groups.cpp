// The joins' group roulette (join_thinning.h group_bound, bidir_connect.cpp):
// a group of a subpath's vertices inside a sphere (join_pool.cpp
// build_group_spheres) is dropped whole with probability 1 - Q, and a vertex
// of a kept group is then kept with probability q / Q. Each vertex is kept
// with probability q, as without groups, only if Q >= q for every vertex of
// the group. Tested on the pool's own spheres, built from random subpaths in
// float as the pool stores them, with the scan's own float geometry
// (JoinThinning::geometry): for camera vertices in random directions, at the
// edge of the cone where the bound is tight (toward the sphere's tangent
// points), just outside the sphere and far from the origin, the probability
// that a vertex's roulette keeps it (the edge in u, by bisection as in
// test_join_range.cpp) never exceeds Q, at the light-side angle most
// favourable for the phase function (din along or against the join) and at
// the vertex's own. Phases: two Gaussian lobes and a backward
// Henyey-Greenstein one; with and without the distance factor. Also: the
// bound culls (Q < 1 for many groups where the lobe is narrow or the
// distance factor acts), so that the test is not vacuous. The
// images' agreement with groups on is test_join_range.cpp's and
// test_guiding_image.cpp's (the pool's joins go through the groups).
#include <catch2/catch.hpp>

#include <array>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/physics/phase.h"
#include "core/util/rng.h"
#include "pathtracer/join_pool.h"
#include "pathtracer/join_thinning.h"

using namespace bs;
using namespace bs::pt;

namespace {

// The u below which the roulette keeps a join of geometry g.
double keep_edge(const JoinThinning& th, const JoinThinning::Geometry& g) {
  auto kept = [&](double u) { return th.roulette(g, u) > 0; };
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

// A pool of random forward-scattering subpaths of 1-40 vertices around
// `origin`, in float as join_pool.cpp stores them, with its group spheres.
JoinPool random_pool(Sampler& s, const Vec3& origin, int subpaths) {
  JoinPool p;
  p.per_beam = subpaths;
  p.hot.assign(6, 0.0f);  // index 0: the placeholder
  uint32_t at = 1;
  for (int q = 0; q < subpaths; ++q) {
    const int n = 1 + static_cast<int>(40 * s.next());
    p.off.push_back(at);
    p.n.push_back(n);
    Vec3 y = origin + 3.0 * unit(s), w = unit(s);
    for (int j = 0; j < n; ++j) {
      y = y + (0.05 + 1.5 * s.next()) * w;
      w = normalize(w + 0.4 * unit(s));
      p.hot.insert(p.hot.end(), {float(y.x), float(y.y), float(y.z), float(w.x), float(w.y), float(w.z)});
    }
    at += n;
  }
  // The rest of the pool as get() reads it (placeholders: only hot and the spheres are tested).
  p.v.assign(at, LightVertex{});
  p.above.assign(at, 0.0);
  p.pc_C3.assign(subpaths, 0.0);
  build_group_spheres(p);
  return p;
}

}  // namespace

TEST_CASE("join groups: the pool's spheres bound every vertex's keep probability", "[pathtracer]") {
  struct PhaseCase {
    const char* name;
    std::unique_ptr<PhaseFunction> ph;
  };
  PhaseCase phases[] = {{"gaussian 0.05", make_gaussian_phase(0.05)},
                        {"gaussian 0.3", make_gaussian_phase(0.3)},
                        {"HG -0.5", make_henyey_greenstein_phase(-0.5)}};
  for (const PhaseCase& pc : phases)
    for (double sigma : {-1.0, 0.0, 1.0}) {  // -1: no distance factor
      JoinThinning th(*pc.ph, 0.01);
      if (sigma >= 0) th.set_range(2.0, sigma);
      for (const Vec3 origin : {Vec3{0, 0, 0}, Vec3{900, -700, 400}}) {
        Sampler s(11, static_cast<uint64_t>(origin.x + 1000), static_cast<uint64_t>(sigma + 2));
        const JoinPool pool = random_pool(s, origin, 60);
        int culled = 0, groups = 0, vertices = 0;
        for (size_t sp = 0; sp < pool.n.size(); ++sp) {
          const SubpathRef sub = pool.get(0, sp);
          for (int g0 = 0; g0 < sub.n; g0 += kJoinGroup) {
            const float* g = sub.bound + 4 * (g0 / kJoinGroup);
            const Vec3 c{g[0], g[1], g[2]};
            const double r = g[3];
            for (int k = 0; k < 40; ++k) {
              // x: around the sphere at 0.5-8 radii + 0.3, or (k % 4 == 3) just
              // outside its surface; cw: random, or (k even) aimed at the
              // sphere's edge, an angle slightly inside or outside the
              // tangent cone, where the bound is tight.
              const Vec3 a = unit(s);
              const double dist = k % 4 == 3 ? r * (1.0003 + 0.01 * s.next()) : 0.3 + r * (0.5 + 7.5 * s.next());
              const Vec3 x = c + dist * a;
              Vec3 cw = unit(s);
              if (k % 2 == 0 && dist > r) {
                const double alpha = std::asin(std::min(1.0, r / dist)) * (0.9 + 0.2 * s.next());
                const Vec3 toward = -a, side = normalize(cross(toward, unit(s)));
                cw = normalize(std::cos(alpha) * toward + std::sin(alpha) * side);
              }
              const float cx[3] = {float(x.x), float(x.y), float(x.z)}, cwf[3] = {float(cw.x), float(cw.y), float(cw.z)};
              const double Q = th.group_bound(cx, cwf, g);
              ++groups;
              if (Q < 1) ++culled;
              // The group's vertices, then two points where the bound is
              // tight: the tangent point toward cw and the nearest point, on
              // the sphere the builder's margin guarantees to hold them.
              std::vector<std::array<float, 6>> pts;
              for (int j = g0 + 1; j <= std::min(sub.n, g0 + kJoinGroup); ++j) {
                std::array<float, 6> h;
                for (int e = 0; e < 6; ++e) h[e] = sub.hot[6 * (j - 1) + e];
                pts.push_back(h);
              }
              const Vec3 xf{cx[0], cx[1], cx[2]}, u = normalize(c - xf);
              // rin: inside the stored sphere by more than the rounding of
              // the points' float coordinates (as the builder's margin keeps
              // real vertices inside it).
              const double ulp = std::max({std::abs(c.x), std::abs(c.y), std::abs(c.z), 1.0}) * 0x1p-23;
              const double d = length(c - xf), rin = r * (1 - 1e-5) - 4 * ulp;
              if (d > r * 1.001 && rin > 0) {
                const Vec3 perp = cw - dot(cw, u) * u;
                const double sa = rin / d, ca = std::sqrt(1 - sa * sa);
                if (length(perp) > 1e-9) {
                  const Vec3 yt = xf + d * ca * (ca * u + sa * normalize(perp));
                  pts.push_back({float(yt.x), float(yt.y), float(yt.z), 0, 0, 1});
                }
                const Vec3 yn = xf + (d - rin) * u;
                pts.push_back({float(yn.x), float(yn.y), float(yn.z), 0, 0, 1});
              }
              for (size_t pi = 0; pi < pts.size(); ++pi) {
                const int j = static_cast<int>(pi);
                std::array<float, 6> h = pts[pi];
                const float dx = h[0] - cx[0], dy = h[1] - cx[1], dz = h[2] - cx[2];
                const float len = std::sqrt(dx * dx + dy * dy + dz * dz);
                if (!(len > 0)) continue;
                double q = keep_edge(th, JoinThinning::geometry(cx, cwf, h.data()));  // its own din
                for (float sign : {1.0f, -1.0f}) {  // din against the join (c2 = 1) and along it (c2 = -1)
                  h[3] = -sign * dx / len, h[4] = -sign * dy / len, h[5] = -sign * dz / len;
                  q = std::max(q, keep_edge(th, JoinThinning::geometry(cx, cwf, h.data())));
                }
                ++vertices;
                INFO(pc.name << " sigma " << sigma << " origin " << origin.x << " subpath " << sp << " group " << g0
                             << " point " << j << " trial " << k << ": keep " << q << " > Q " << Q);
                REQUIRE(q <= Q);
              }
            }
          }
        }
        INFO(pc.name << " sigma " << sigma << ": " << culled << " of " << groups << " groups with Q < 1, " << vertices
                     << " vertices");
        CHECK(vertices > 20000);
        // Where the lobe is narrow or the distance factor acts, many groups
        // are bounded below 1 (a wide lobe alone leaves q near 1 everywhere).
        if (pc.name == std::string("gaussian 0.05") || sigma > 0) CHECK(culled > groups / 10);
      }
    }
}
