#pragma once
// What one batch of photons accumulates (plain sums over its photons), and the
// in-order reduction of batches into means and standard errors.
//
// Standard errors: batch b has n_b photons and batch means m_b = X_b / n_b.
// A weighted Welford (West 1979) pass in batch order gives the mean and
// S = sum_b n_b (m_b - mean)^2; the per-photon variance is S / (B - 1) and the
// variance of the mean S / ((B - 1) N), N = sum_b n_b. The same pass keeps
// co-moments for ratios (M2/M0, the mean cosine), whose se follows from the
// delta method.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "cyl_tally.h"

namespace bs::pc {

inline constexpr int kOrders = 5;  // 0 = direct, 1, 2, 3, 4 = four or more

// Indices into BatchTally::totals.
enum Total : int {
  kLaunched, kAbsorbed, kEscapedZ0, kEscapedZ1, kEscapedElsewhere,
  kRouletteKilled, kRouletteGained, kKilledMaxOrder, kCollisions,
  kWalkCapped,         // weight of the walks ended at the collision cap (W), in the energy balance
  kWalkCappedPhotons,  // 1 per capped walk (a count, not an energy)
  kNumTotals
};

struct BatchTally {
  int nz = 0, nr = 0;
  uint64_t photons = 0;
  std::vector<double> fluence;  // kOrders planes of nz * nr: w * length sums, length (x weight)
  std::vector<double> m0, m2;   // kOrders planes of nz + 1 plane crossings
  std::vector<double> m0_in, m2_in;  // nz + 1: scattered light crossing at r < r_max
  double totals[kNumTotals] = {};
  double totals_c[kNumTotals] = {};  // Neumaier compensation of totals
  std::vector<double> cos_w, cos_wc;  // per diagnostic path length: sum w, sum w cos
  TrackScratch scratch;               // work space of score_track (not a tally)

  BatchTally(int nz_, int nr_, size_t n_cos);
  void clear();
  // Adds one photon's totals with compensated summation, so that the energy
  // balance of a batch holds to the rounding of a single photon's sums.
  void add_totals(const double* v);
  double total(int q) const { return totals[q] + totals_c[q]; }
  double* fluence_of(int order) { return fluence.data() + static_cast<size_t>(order) * nz * nr; }
  double* m0_of(int order) { return m0.data() + static_cast<size_t>(order) * (nz + 1); }
  double* m2_of(int order) { return m2.data() + static_cast<size_t>(order) * (nz + 1); }
};

// Weighted Welford over batches, one element per value (optionally with a
// co-moment against a second, paired array of the same size).
class BatchMoments {
 public:
  explicit BatchMoments(size_t n, bool paired = false);
  // x[i] (and y[i] if paired) are the batch sums; n_b the batch's photons.
  void add(const double* x, const double* y, double n_b);
  size_t size() const { return mean_x_.size(); }
  uint64_t batches() const { return batches_; }
  double photons() const { return w_; }
  double mean(size_t i) const { return mean_x_[i]; }
  double mean_y(size_t i) const { return mean_y_[i]; }
  double se(size_t i) const;    // of mean(i)
  double se_y(size_t i) const;  // of mean_y(i)
  // x/y ratio estimate mean_x/mean_y and its se (delta method); 0 where mean_y is 0.
  double ratio(size_t i) const;
  double ratio_se(size_t i) const;
  // The exact state (batches, photons, every running sum), appended to out;
  // load() reads the same layout back from in and returns the values used.
  void save(std::vector<double>& out) const;
  size_t load(const double* in, size_t available);
  size_t state_size() const { return 2 + mean_x_.size() * (paired_ ? 5 : 2); }

 private:
  bool paired_;
  uint64_t batches_ = 0;
  double w_ = 0;
  std::vector<double> mean_x_, s_x_, mean_y_, s_y_, c_xy_;
};

}  // namespace bs::pc
