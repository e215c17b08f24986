#pragma once
// A stored light subpath y_1 .. y_n (light_walk.h) with the camera walk's
// densities of its vertices, for the whole-path MIS of path_mis.h.
#include <vector>

#include "pathtracer/light_walk.h"

namespace bs::pt {

struct LightSubpath {
  LightVertex v[kMaxMisVertices + 1];  // v[1 .. n]
  int n = 0;
  // above[m]: sum over the techniques above t = k - m (y_1 .. y_m light-sampled)
  // of p_u / p_t from the fixed densities, for m <= n - 2 and n >= 3.
  double above[kMaxMisVertices + 1];
  // The camera walk's density of y_m sampled from y_{m+1} after y_{m+2} (m <= n - 2).
  double pc_fixed(int m) const {
    const LightVertex& b = v[m + 1];
    return v[m + 2].p_in * v[m].sr * b.T_in / (b.t_in * b.t_in);
  }
  // Fills mis.pl / mis.pc for the path's vertices x_{i+1} .. x_k = y_j .. y_1
  // that do not depend on what y_j is joined to: pl for all, pc for y_{j-2} .. y_2.
  void fill_fixed(MisPath& mis, int i, int j) const {
    for (int m = 1; m <= j; ++m) mis.pl[i + j + 1 - m] = v[m].pl;
    for (int m = 2; m <= j - 2; ++m) mis.pc[i + j + 1 - m] = pc_fixed(m);
  }
};

// One stored light subpath per beam, for the joins of one camera path.
struct JoinSubpaths {
  struct Beam {
    LightSubpath sub;
    double pc_C3 = 0;  // pc_C of y_1 reached from y_2 after y_3 (n >= 3)
  };
  std::vector<Beam> beam;
};

}  // namespace bs::pt
