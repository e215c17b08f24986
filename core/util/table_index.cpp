#include "core/util/table_index.h"

#include <algorithm>

namespace bs {

namespace {
size_t pow2_at_least(size_t n) {
  size_t p = 1;
  while (p < n) p <<= 1;
  return p;
}
}  // namespace

TableIndex::TableIndex(const std::vector<double>& h, const std::vector<double>& rho) : knots_(h.size()) {
  const size_t pieces = knots_ > 1 ? knots_ - 1 : 0;
  leaves_ = pow2_at_least(std::max<size_t>(pieces, 1));
  sum_.assign(2 * leaves_, 0.0);
  for (size_t j = 0; j < pieces; ++j) sum_[leaves_ + j] = 0.5 * (rho[j] + rho[j + 1]) * (h[j + 1] - h[j]);
  for (size_t n = leaves_ - 1; n >= 1; --n) sum_[n] = sum_[2 * n] + sum_[2 * n + 1];
  knot_leaves_ = pow2_at_least(std::max<size_t>(knots_, 1));
  max_.assign(2 * knot_leaves_, 0.0);
  for (size_t k = 0; k < knots_; ++k) max_[knot_leaves_ + k] = rho[k];
  for (size_t n = knot_leaves_ - 1; n >= 1; --n) max_[n] = std::max(max_[2 * n], max_[2 * n + 1]);
}

double TableIndex::sum(size_t a, size_t b) const {
  double left = 0, right = 0;
  for (a += leaves_, b += leaves_; a < b; a >>= 1, b >>= 1) {
    if (a & 1) left += sum_[a++];
    if (b & 1) right = sum_[--b] + right;
  }
  return left + right;
}

double TableIndex::max_knot(size_t a, size_t b) const {
  double m = 0;
  for (a += knot_leaves_, b += knot_leaves_; a < b; a >>= 1, b >>= 1) {
    if (a & 1) m = std::max(m, max_[a++]);
    if (b & 1) m = std::max(m, max_[--b]);
  }
  return m;
}

namespace {

// Node n covers pieces [lo, hi). The run [a, b) is walked in the direction
// given; a node inside the run is passed whole when it holds less than need,
// else entered, child by child in the same direction, down to its piece.
struct Finder {
  const std::vector<double>& sum;
  size_t leaves, a, b;
  double scale;
  bool up;
  double& need;
  size_t& j;

  bool visit(size_t n, size_t lo, size_t hi) const {
    if (hi <= a || lo >= b) return false;
    if (a <= lo && hi <= b) {
      const double s = sum[n] / scale;
      if (s < need) {
        need -= s;
        return false;
      }
      while (n < leaves) {
        const size_t first = up ? 2 * n : 2 * n + 1;
        const double f = sum[first] / scale;
        if (f < need) {
          need -= f;
          n = up ? 2 * n + 1 : 2 * n;
        } else {
          n = first;
        }
      }
      j = n - leaves;
      return true;
    }
    const size_t mid = lo + (hi - lo) / 2;
    if (up) return visit(2 * n, lo, mid) || visit(2 * n + 1, mid, hi);
    return visit(2 * n + 1, mid, hi) || visit(2 * n, lo, mid);
  }
};

}  // namespace

bool TableIndex::find_up(size_t a, size_t b, double scale, double& need, size_t& j) const {
  return Finder{sum_, leaves_, a, b, scale, true, need, j}.visit(1, 0, leaves_);
}

bool TableIndex::find_down(size_t a, size_t b, double scale, double& need, size_t& j) const {
  return Finder{sum_, leaves_, a, b, scale, false, need, j}.visit(1, 0, leaves_);
}

}  // namespace bs
