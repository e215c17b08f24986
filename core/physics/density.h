#pragma once
// Density profile rho(h) of a layered medium, where h = dot(x, axis) is the
// layer coordinate (length units) along a fixed world axis. rho is
// dimensionless: the coefficients are sigma * rho (docs/paper-notes.md, "Notation").
//  - constant:    rho(h) = rho0
//  - table:       piecewise linear through knots (h_k, rho_k), constant outside
//  - exponential: rho(h) = rho0 * exp(-(h - h_ref) / H)
// An optional slab [h_min, h_max] makes the medium vacuum outside it.
// Every integral below is in closed form (exact for each profile).
//
// Tables: every query costs O(log knots) (core/util/table_index.h: sums of whole
// pieces from a tree built on the first query, the knots a ray crosses found
// by binary search). The knots must not change once a profile has been
// queried (copy it and change the copy, or assign a whole new profile).
#include <atomic>
#include <memory>
#include <mutex>
#include <vector>

#include "core/util/math.h"

namespace bs {

class TableIndex;

// The table index of one profile, built on first use (thread-safe). A copy
// starts empty and builds its own: it holds other knot vectors.
class TableIndexCache {
 public:
  TableIndexCache();
  ~TableIndexCache();
  TableIndexCache(const TableIndexCache&);
  TableIndexCache& operator=(const TableIndexCache&);
  const TableIndex& get(const std::vector<double>& h, const std::vector<double>& rho) const;

 private:
  mutable std::mutex mutex_;
  mutable std::unique_ptr<const TableIndex> owner_;
  mutable std::atomic<const TableIndex*> ready_{nullptr};
  mutable const double* built_h_ = nullptr;  // the knot data it was built from
  mutable const double* built_rho_ = nullptr;
};

struct DensityProfile {
  enum class Kind { Constant, Table, Exponential };
  Kind kind = Kind::Constant;
  Vec3 axis{0, 0, 1};            // unit
  double rho0 = 1.0;             // constant value, or exponential value at h_ref
  double h_ref = 0.0;            // exponential reference height, length
  double scale_height = 1.0;     // exponential H, length (> 0)
  std::vector<double> knot_h;    // table knots, strictly increasing, length
  std::vector<double> knot_rho;  // table values, >= 0
  double h_min = -kInf, h_max = kInf;  // slab bounds, length

  bool bounded() const { return std::isfinite(h_min) || std::isfinite(h_max); }
  bool homogeneous() const { return kind == Kind::Constant && !bounded(); }
  double rho_at_h(double h) const;
  double rho_at(const Vec3& x) const { return rho_at_h(dot(x, axis)); }
  // Column density int_0^dt rho(h0 + mu s) ds along a ray whose layer
  // coordinate starts at h0 and changes at rate mu = dot(dir, axis) (length).
  double column(double h0, double mu, double dt) const;
  // The dt >= 0 at which column(h0, mu, dt) reaches `target` (>= 0), or +inf
  // when the ray never accumulates that much.
  double invert_column(double h0, double mu, double target) const;
  // Largest rho along [0, dt] (for majorants and step control).
  double max_rho(double h0, double mu, double dt) const;

 private:
  // Calls f(t_a, t_b, rho_a, rho_b) for consecutive pieces of [0, dt] on which
  // rho is linear in t (table) or smooth (others: one piece); stops when f
  // returns true. For a table the whole pieces between the first and the last
  // knot crossed go to run(a, b) instead (pieces j in [a, b), knot index
  // order, in t order if mu > 0 and reversed if mu < 0): the partial pieces at
  // either end go to f.
  template <class F, class R>
  void for_each_piece(double h0, double mu, double dt, F&& f, R&& run) const;
  const TableIndex& index() const { return index_.get(knot_h, knot_rho); }
  TableIndexCache index_;
};

}  // namespace bs
