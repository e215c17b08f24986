#pragma once
// Range queries over a density table's pieces in O(log knots), for
// density.cpp: the integral of rho over a run of whole pieces, the first piece
// at which a running integral reaches a target, and the largest knot value in
// a run. Piece j is [h_j, h_{j+1}] with integral w_j = (rho_j + rho_{j+1}) / 2
// (h_{j+1} - h_j) >= 0.
//
// Why trees and not prefix sums: w_j >= 0, so a tree node (the sum of a block
// of pieces) carries only its own rounding, ~log2(knots) ulps; a difference of
// prefix sums would carry the rounding of everything before it, which next to
// a 1e6 density jump or after a thick layer is far more than the run itself.
#include <cstddef>
#include <vector>

namespace bs {

class TableIndex {
 public:
  TableIndex(const std::vector<double>& h, const std::vector<double>& rho);
  size_t knots() const { return knots_; }
  double piece(size_t j) const { return sum_[leaves_ + j]; }
  // Sum of w_j for j in [a, b) (0 if b <= a).
  double sum(size_t a, size_t b) const;
  // The first piece j >= a (up, j < b) or the last piece j < b (down, j >= a)
  // at which the integral accumulated from the start of the run, in units of
  // h times 1 / scale, reaches `need`; need is reduced by the whole pieces
  // passed. Returns false (need reduced by the whole run) if the run is short.
  bool find_up(size_t a, size_t b, double scale, double& need, size_t& j) const;
  bool find_down(size_t a, size_t b, double scale, double& need, size_t& j) const;
  // Largest rho_k for k in [a, b) (0 if b <= a).
  double max_knot(size_t a, size_t b) const;

 private:
  size_t knots_ = 0, leaves_ = 1, knot_leaves_ = 1;
  std::vector<double> sum_;  // 1-based heap over the pieces, leaves at [leaves_, 2 leaves_)
  std::vector<double> max_;  // the same over the knot values
};

}  // namespace bs
