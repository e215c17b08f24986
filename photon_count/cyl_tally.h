#pragma once
// Exact track-length scoring of straight path pieces on the cylindrical
// (z, r) grid of core/scene/scene.h PsiGrid, in the beam frame (z = axis, r = sqrt(x^2 + y^2)).
//
// A piece p + d t, t in [0, L] (L may be +inf), deposits w * (length inside
// bin) into bin (i, j) = z in [i dz, (i+1) dz), r in [j dr, (j+1) dr). Bin
// edges are crossed exactly: z planes are linear in t, and r^2(t) is a
// quadratic; about its closest approach t_s to the axis (radius r_min) the
// cylinder R is crossed at t_s -+ sqrt((R - r_min)(R + r_min)) / |d_xy|.
// r(t) falls until t_s and rises after, so the crossing times of each family
// (z planes; falling cylinders, then rising ones) come out sorted; they are
// computed first (no dependence between them), clamped to the clipped piece,
// and merged without branches, each step adding w * (t - t_prev) to the
// current bin. The bin indices follow from counting crossings, so they stay in
// range whatever the rounding; the lengths add up to the clipped length to
// rounding, and a rounding-level mis-assignment can only happen at a bin edge.
#include <vector>

#include "core/util/math.h"
#include "core/scene/scene.h"

namespace bs::pc {

struct CylGrid {
  int nz = 0, nr = 0;
  double dz = 0, dr = 0, z_max = 0, r_max = 0, r_max2 = 0;
  double inv_dz = 0, inv_dr = 0;  // 1/dz, 1/dr (1/length): bin guesses, always corrected or clamped
  std::vector<double> r_edges;  // r_edges[j] = j dr, j = 0..nr (length), exact products as before
  explicit CylGrid(const PsiGrid& g);
  double z_edge(int i) const { return i * dz; }  // plane i, length
  double r_edge(int j) const { return j * dr; }  // cylinder j, length
  // Volume of bin (i, j), length^3 (the same for every i).
  double volume(int j) const { return kPi * dr * dr * (2.0 * j + 1.0) * dz; }
};

// Per-thread work space of score_track (crossing times and the bin after each).
struct TrackScratch {
  std::vector<double> tz, tr;  // nz + 1, 2 nr + 1 entries (one sentinel each)
  std::vector<int> col;        // r bin after each cylinder crossing (one padding entry in front)
  TrackScratch(int nz, int nr);
};

// Adds w * length-in-bin to bins[i * nr + j] for the piece p + d t, t in [0, L].
// d must be a unit vector. Pieces outside the grid cost a few comparisons.
void score_track(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* bins,
                 TrackScratch& scratch);
// The same with a scratch of its own (tests, one-off calls).
void score_track(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* bins);

// Both tallies of one piece at once (either may be null), sharing the set-up.
void score_piece(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* bins, double* m0,
                 double* m2, double* m0_in, double* m2_in, TrackScratch& scratch);

// Plane crossings of the same piece at z_i = i dz, i = 0..nz, over the whole
// plane: m0[i] += w * sign(d_z), m2[i] += w * sign(d_z) * r^2 at the crossing.
// Forward pieces count planes with z_a <= z_i < z_b, backward ones z_b < z_i <= z_a.
// If m0_in is not null, crossings at r < r_max are also added to m0_in, m2_in.
void score_planes(const CylGrid& g, const Vec3& p, const Vec3& d, double L, double w, double* m0, double* m2,
                  double* m0_in = nullptr, double* m2_in = nullptr);

}  // namespace bs::pc
