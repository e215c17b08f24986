// The joins' closed-form share (path_share.h join_share_closed, from the
// running sums CameraPath::below and SubpathRef::above) against the general
// one (mis_path(..).share, path_mis.h's loop over every technique) on random
// paths: the same balance heuristic, so equal up to rounding. Any slip in one
// term of either (a density on the wrong vertex, a missing F) moves the share
// by far more than the tolerance.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

#include "core/util/rng.h"
#include "pathtracer/path_share.h"

using namespace bs;
using namespace bs::pt;

namespace {

// Log-uniform in [e^-spread, e^spread]: densities over several decades, so
// that the shares spread over (0, 1).
double lu(Sampler& s, double spread = 2.5) { return std::exp(spread * (2 * s.next() - 1)); }

// Camera side x_1 .. x_i as trace() records it (camera_walk.cpp), then its below[].
void random_camera(CameraPath& cp, int i, bool light_tracing, Sampler& s) {
  cp.n_below = 0;
  cp.active = true;
  cp.F = light_tracing ? lu(s) : 0.0;
  for (int m = 1; m <= i; ++m) {
    CameraPath::Rec& r = cp.rec[m];
    r.sr = lu(s, 1);
    r.d_back = lu(s, 1);
    r.T_back = std::exp(-r.sr * r.d_back);
    r.pc = vertex_density(m == 1 ? 1.0 : cp.rec[m - 1].pdir, r.sr, r.T_back, r.d_back);
    if (m < i) cp.set_direction(m, lu(s), lu(s));  // x_i's direction is the join's
  }
  cp.extend_below(i);
}

// Light side y_1 .. y_n as walk_light and LightSubpath::store leave it.
void random_light(LightSubpath& sub, int n, Sampler& s) {
  sub.n = n;
  for (int m = 1; m <= n; ++m) {
    LightVertex& v = sub.v[m];
    v.sr = lu(s, 1);
    v.t_in = lu(s, 1);
    v.T_in = std::exp(-v.sr * v.t_in);
    v.p_in = lu(s);
    v.pl = m == 1 ? lu(s) : vertex_density(v.p_in, v.sr, v.T_in, v.t_in);
    v.pc_rev = lu(s);
  }
  sub.pc_C3 = lu(s);
  sub.finish_above();
}

}  // namespace

TEST_CASE("MIS: the joins' closed-form share equals the general one on random paths", "[pathtracer]") {
  Sampler s(2026, 17, 5);
  const auto cp = std::make_unique<CameraPath>();
  const auto sub = std::make_unique<LightSubpath>();
  double worst = 0;
  int mid = 0, n = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const int i = 1 + static_cast<int>(s.next() * 24), j = 1 + static_cast<int>(s.next() * 24);
    REQUIRE(i + j <= kMaxJoinVertices);
    random_camera(*cp, i, trial % 3 != 0, s);
    random_light(*sub, j + static_cast<int>(s.next() * 3), s);  // the subpath may go on beyond y_j
    const SubpathRef ref = sub->ref();
    Joint c;
    c.pl_i1 = lu(s);
    c.pl_i = lu(s);
    c.pc_y = lu(s);
    c.pc_y1 = lu(s);
    // The last-vertex density of y_1 is the subpath's own from y_3 on (SubpathRef::pc_C3).
    c.pc_C = j >= 3 ? ref.pc_C3 : lu(s);
    const double fast = join_share_closed(*cp, i, ref, j, c);
    const double general = mis_path(cp.get(), i, LightEnd{&ref, j}, c, cp->F, true).share(i);
    INFO("i = " << i << ", j = " << j << ", F = " << cp->F << ": closed " << fast << ", general " << general);
    REQUIRE(general > 0);
    CHECK(std::abs(fast - general) <= 1e-12 * general);
    worst = std::max(worst, std::abs(fast - general) / general);
    mid += general > 1e-3 && general < 0.95;
    ++n;
  }
  INFO("worst relative difference " << worst);
  CHECK(mid > n / 10);  // many shares far from 0 and 1 (measured: a fifth), where every term weighs
}
