#pragma once
// Exact track-length scoring of straight path pieces on the cylindrical
// (z, r) grid of core/scene.h PsiGrid, in the beam frame (z = axis, r = sqrt(x^2 + y^2)).
//
// A piece p + d t, t in [0, L] (L may be +inf), deposits w * (length inside
// bin) into bin (i, j) = z in [i dz, (i+1) dz), r in [j dr, (j+1) dr). Bin
// edges are crossed exactly: z planes are linear in t, and r^2(t) is a
// quadratic whose cylinder crossings come from the root formulas written
// without cancellation. r(t) falls until the closest approach to the axis and
// rises after, so each of the two monotone parts is walked like a DDA.
// The lengths of the pieces add up to the clipped length to rounding; a
// rounding-level mis-assignment can only happen at a bin edge.
#include <vector>

#include "core/math.h"
#include "core/scene.h"

namespace bs::pc {

struct CylGrid {
  int nz = 0, nr = 0;
  double dz = 0, dr = 0, z_max = 0, r_max = 0, r_max2 = 0;
  explicit CylGrid(const PsiGrid& g);
  double z_edge(int i) const { return i * dz; }  // plane i, length
  double r_edge(int j) const { return j * dr; }  // cylinder j, length
  // Volume of bin (i, j), length^3 (the same for every i).
  double volume(int j) const { return kPi * dr * dr * (2.0 * j + 1.0) * dz; }
};

// Adds w * length-in-bin to bins[i * nr + j] for the piece p + d t, t in [0, L].
// d must be a unit vector. Pieces outside the grid cost a few comparisons.
void score_track(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* bins);

// Plane crossings of the same piece at z_i = i dz, i = 0..nz, over the whole
// plane: m0[i] += w * sign(d_z), m2[i] += w * sign(d_z) * r^2 at the crossing.
// Forward pieces count planes with z_a <= z_i < z_b, backward ones z_b < z_i <= z_a.
// If m0_in is not null, crossings at r < r_max are also added to m0_in, m2_in.
void score_planes(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* m0, double* m2,
                  double* m0_in = nullptr, double* m2_in = nullptr);

}  // namespace bs::pc
