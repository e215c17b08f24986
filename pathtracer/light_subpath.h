#pragma once
// Stored light subpaths y_1 .. y_n (light_walk.h) with the camera walk's
// densities of their vertices, for the whole-path MIS of path_mis.h:
// LightSubpath, one being built (light_tracer.cpp, join_pool.cpp), and
// SubpathRef, read access to one, wherever it is kept.
#include <vector>

#include "pathtracer/guided_direction.h"
#include "pathtracer/light_walk.h"

namespace bs::pt {

inline constexpr int kJoinGroup = 16;  // vertices per bounding sphere of SubpathRef::bound

struct SubpathRef {
  const LightVertex* v = nullptr;  // v[1 .. n]
  const double* above = nullptr;   // above[1 .. n - 2] (LightSubpath::above)
  int n = 0;
  double pc_C3 = 0;                // pc_C of y_1 reached from y_2 after y_3 (n >= 3)
  const float* hot = nullptr;      // optional: y and din of v[1 .. n] as floats, 6 per vertex (join_pool.h)
  // With hot: per group g of kJoinGroup vertices (v[1 + G g .. G g + G]), the
  // centre (x, y, z) and radius of a sphere holding their y, 4 floats each
  // (length): bidir_connect.cpp skips a group by one roulette on its bound.
  const float* bound = nullptr;
  // The camera walk's density of y_m sampled from y_{m+1} after y_{m+2} (m <= n - 2).
  double pc_fixed(int m) const {
    const LightVertex& b = v[m + 1];
    return vertex_density(v[m + 2].pc_rev, v[m].sr, b.T_in, b.t_in);
  }
  // Fills mis.pl / mis.pc for the path's vertices x_{i+1} .. x_k = y_j .. y_1
  // that do not depend on what y_j is joined to: pl for all, pc for y_{j-2} .. y_2.
  void fill_fixed(MisPath& mis, int i, int j) const {
    for (int m = 1; m <= j; ++m) mis.pl[i + j + 1 - m] = v[m].pl;
    for (int m = 2; m <= j - 2; ++m) mis.pc[i + j + 1 - m] = pc_fixed(m);
  }
};

struct LightSubpath {
  LightVertex v[kMaxMisVertices + 1];  // v[1 .. n]
  int n = 0;
  // above[m]: sum over the techniques above t = k - m (y_1 .. y_m light-sampled)
  // of p_u / p_t from the fixed densities, for m <= n - 2 and n >= 3.
  double above[kMaxMisVertices + 1];
  double pc_C3 = 0;
  SubpathRef ref() const { return {v, above, n, pc_C3, nullptr, nullptr}; }
  // Stores vertex j as walk_light gives it, with the camera guide's view of it
  // (LightVertex::cell, pc_rev): the camera at y_{j-1}, arriving from y_j
  // (light leaving along din_j), heads to y_{j-2} (direction -din_{j-1}).
  void store(int j, const LightVertex& lv, const CameraGuide& g) {
    LightVertex& x = v[j];
    x = lv;
    n = j;
    x.cell = g.find(x.y);
    x.pc_rev = j >= 3 ? g.pdf(v[j - 1].cell, x.din, -v[j - 1].din, x.p_in) : x.p_in;
  }
  // Fills above[] from pc_C3 (set by the caller when n >= 3).
  void finish_above() {
    if (n < 3) return;
    const SubpathRef r = ref();
    above[1] = pc_C3 / v[1].pl;
    for (int m = 2; m <= n - 2; ++m) above[m] = r.pc_fixed(m) / v[m].pl * (1 + above[m - 1]);
  }
};

}  // namespace bs::pt
