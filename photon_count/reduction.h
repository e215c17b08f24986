#pragma once
// The in-order reduction of count_photons: each whole batch (batch_tally.h
// BatchTally) folded into the running moments of every tally asked for, the
// exact state of that fold for --resume (photon_count.h PhotonCountState),
// and the per-photon means and standard errors it ends in.
//
// Batches must come in index order: the floating-point sums then depend only
// on (scene, settings, seed), never on the thread count or the wave size.
// The reducers of a tally left out are empty, so the state's size depends on
// the tallies (as well as on the grid and cosine_at).
#include <cstddef>
#include <vector>

#include "batch_tally.h"
#include "cyl_tally.h"
#include "photon_count.h"

namespace bs::pc {

class BatchReduction {
 public:
  BatchReduction(const CylGrid& g, const Tallies& want, size_t n_cos);
  // Continues from a saved state; throws InputError unless its size fits
  // this grid, these tallies and cosine_at.
  void load(const std::vector<double>& values);
  // Folds in one whole batch (t.photons of them; its scratch is untouched).
  void add(const BatchTally& t);
  uint64_t batches() const { return totals_.batches(); }  // every reducer sees the same batches
  // --rel-error's stop rule: the median relative se of psi over the inner
  // bins (j < ceil(nr/2), psi > 0), +inf if there is none.
  double median_rel_se_psi() const;
  // Appends the state (every reducer, then the Neumaier sums of the totals).
  void save(std::vector<double>& values) const;
  // Per photon, per unit volume for the fluence: the Tally fields of `res`
  // for the tallies asked for, the totals and the mean cosine. `photons` is
  // the count of every batch folded in (with a resume: all runs).
  void fill(PhotonCountResult& res, uint64_t photons) const;

 private:
  // In the order of PhotonCountState::values (the totals' sums follow them).
  std::vector<BatchMoments*> reducers();
  std::vector<const BatchMoments*> reducers() const;
  void add_psi(const BatchTally& t, double n);
  void add_moments(const BatchTally& t, double n);
  void add_totals(const BatchTally& t, double n);
  void fill_fluence(PhotonCountResult& res) const;
  void fill_moments(PhotonCountResult& res) const;
  void fill_totals(PhotonCountResult& res, uint64_t photons) const;

  CylGrid grid_;
  Tallies want_;
  size_t bins_, planes_;
  BatchMoments fluence_, psi_;  // kOrders * bins (orders or direct asked for), bins (psi)
  BatchMoments planes_scat_;    // x = M2, y = M0 of orders >= 1, per plane
  BatchMoments planes_in_;      // the same for crossings at r < r_max
  BatchMoments m0_order_, m2_order_;  // kOrders * planes
  BatchMoments totals_, cosine_;
  double total_sums_[kNumTotals] = {}, total_comp_[kNumTotals] = {};  // Neumaier, as within the batches
  std::vector<double> psi_sum_, m2_scat_, m0_scat_;  // per-batch scratch of add()
};

}  // namespace bs::pc
