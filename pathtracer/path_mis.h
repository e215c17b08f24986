#pragma once
// Multiple importance sampling over whole paths of multiple scattering in the
// medium: camera x_0, medium vertices x_1 .. x_k (k >= 2), beam source S.
// The techniques that make such a path, indexed by t:
//   t = 0      L    a light subpath samples x_k .. x_1 and connects x_1 to the
//                   camera (light_tracer.h; n_L subpaths per pass);
//   t = i      X_i  the camera path samples x_1 .. x_i, a light subpath
//                   x_k .. x_{i+1}, and the two are joined (bidir_connect.cpp;
//                   one light subpath per camera path);
//   t = k      C    the camera path samples x_1 .. x_{k-1} and its last-vertex
//                   strategies (dist, eq, bp, line) x_k (integrator.cpp).
// With pc_m / pl_m the densities of x_m as the camera / light walk samples it
// (volume measure; the camera's x_1 per unit normalised pixel measure), the
// techniques' densities are in the ratios
//   X_1 / L = pc_1 / (F pl_1),   F = n_L A cos^3 (camera.h footprint),
//   X_{i+1} / X_i = pc_{i+1} / pl_{i+1},
//   C / X_{k-1} = pc_C / pl_k,   pc_C the last-vertex strategies' density,
// and each technique weighs its sample by its balance-heuristic share
// p_t / sum_t' p_t'. Russian roulette is left out of every density (each
// technique's own estimate is unbiased; the shares only need to sum to one).
// Vertex k, the one lit by the beam, is in volume measure for B_l > 0 and per
// length on a pencil beam's axis for pl_k and pc_C alike.
#include <algorithm>
#include <cmath>

namespace bs::pt {

// Paths longer than this are left to C alone (their share is 1): enough for
// the energy that matters, and it bounds the per-path arrays.
inline constexpr int kMaxMisVertices = 256;
// Joins use at most this many vertices on either side.
inline constexpr int kMaxJoinVertices = 64;

// The volume density of a vertex reached from the one before it by a
// direction of density pdir (1/sr) and a free flight of length t through
// transmittance T, where sigma_t rho = sr (1/length): every pc_m and pl_m of a
// medium vertex is one of these (the camera's x_1 with pdir = 1 per unit
// normalised pixel measure).
inline double vertex_density(double pdir, double sr, double T, double t) { return pdir * sr * T / (t * t); }

struct MisPath {
  int k = 0;                          // scattering events
  double pc[kMaxMisVertices + 1];     // pc[m], m = 1 .. k-1 (not zeroed: set what k needs)
  double pl[kMaxMisVertices + 1];     // pl[m], m = 1 .. k
  double pc_C = 0;                    // C's density of x_k
  double F = 0;                       // n_L A cos^3; 0: no light tracing
  bool joins = false;                 // technique X is on

  bool allowed(int t) const {
    if (t == 0) return F > 0;
    if (t == k) return true;
    return joins && t <= kMaxJoinVertices && k - t <= kMaxJoinVertices;
  }
  // ratio p_{t+1} / p_t
  double step(int t) const {
    if (t == 0) return pc[1] / (F * pl[1]);
    if (t == k - 1) return pc_C / pl[k];
    return pc[t + 1] / pl[t + 1];
  }
  // its inverse p_t / p_{t+1}, as one division: the walk toward the camera
  // multiplies by it, so its loop-carried chain is a product, not a division.
  double inv_step(int t) const {
    if (t == 0) return F * pl[1] / pc[1];
    if (t == k - 1) return pl[k] / pc_C;
    return pl[t + 1] / pc[t + 1];
  }
  // The balance-heuristic share of technique t (0 if t cannot make this path).
  double share(int t) const {
    if (k > kMaxMisVertices) return t == k ? 1.0 : 0.0;
    if (!allowed(t)) return 0.0;
    double sum = 1, r = 1;
    for (int u = t - 1; u >= 0; --u) {  // toward the camera
      r *= inv_step(u);
      if (std::isnan(r) || std::isinf(r)) return 0.0;  // t is negligible beside u
      if (r == 0) break;                              // u and all below cannot make the path
      if (allowed(u)) sum += r;
    }
    r = 1;
    for (int u = t + 1; u <= k; ++u) {  // toward the light
      r *= step(u - 1);
      if (std::isnan(r) || std::isinf(r)) return 0.0;
      if (r == 0) break;
      if (allowed(u)) sum += r;
    }
    return std::isfinite(sum) ? 1.0 / sum : 0.0;
  }
};

}  // namespace bs::pt
