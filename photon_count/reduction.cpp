#include "reduction.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "core/util/error.h"

namespace bs::pc {

namespace {

// out = m's mean and se of elements [offset, offset + n), each times scale(i).
template <class Scale>
void fill_tally(Tally& out, const BatchMoments& m, size_t offset, size_t n, Scale scale) {
  out.mean.resize(n);
  out.se.resize(n);
  for (size_t i = 0; i < n; ++i) {
    out.mean[i] = m.mean(offset + i) * scale(i);
    out.se[i] = m.se(offset + i) * scale(i);
  }
}

double one(size_t) { return 1.0; }

// From a paired reducer (x = M2, y = M0): M0 = the mean of y, r2 = x / y.
void fill_pair(Tally& m0, Tally& r2, const BatchMoments& m) {
  const size_t n = m.size();
  for (Tally* t : {&m0, &r2}) t->mean.resize(n), t->se.resize(n);
  for (size_t i = 0; i < n; ++i) {
    m0.mean[i] = m.mean_y(i);
    m0.se[i] = m.se_y(i);
    r2.mean[i] = m.ratio(i);
    r2.se[i] = m.ratio_se(i);
  }
}

size_t fluence_size(const Tallies& want, size_t bins) { return want.orders || want.direct ? kOrders * bins : 0; }

}  // namespace

BatchReduction::BatchReduction(const CylGrid& g, const Tallies& want, size_t n_cos)
    : grid_(g),
      want_(want),
      bins_(static_cast<size_t>(g.nz) * g.nr),
      planes_(static_cast<size_t>(g.nz) + 1),
      fluence_(fluence_size(want, bins_)),
      psi_(want.psi ? bins_ : 0),
      planes_scat_(want.moments ? planes_ : 0, true),
      planes_in_(want.moments ? planes_ : 0, true),
      m0_order_(want.moments ? kOrders * planes_ : 0),
      m2_order_(want.moments ? kOrders * planes_ : 0),
      totals_(kNumTotals),
      cosine_(n_cos, true),
      psi_sum_(bins_),
      m2_scat_(planes_),
      m0_scat_(planes_) {}

std::vector<BatchMoments*> BatchReduction::reducers() {
  return {&fluence_, &psi_, &planes_scat_, &planes_in_, &m0_order_, &m2_order_, &totals_, &cosine_};
}

std::vector<const BatchMoments*> BatchReduction::reducers() const {
  return {&fluence_, &psi_, &planes_scat_, &planes_in_, &m0_order_, &m2_order_, &totals_, &cosine_};
}

void BatchReduction::load(const std::vector<double>& values) {
  size_t need = 2 * kNumTotals;
  for (const BatchMoments* m : reducers()) need += m->state_size();
  if (values.size() != need)
    throw InputError(fmt::format("resume: the file's state has {} values, this scene and settings need {}",
                                 values.size(), need));
  const double* in = values.data();
  for (BatchMoments* m : reducers()) in += m->load(in, m->state_size());
  std::copy(in, in + kNumTotals, total_sums_);
  std::copy(in + kNumTotals, in + 2 * kNumTotals, total_comp_);
}

void BatchReduction::save(std::vector<double>& values) const {
  for (const BatchMoments* m : reducers()) m->save(values);
  values.insert(values.end(), total_sums_, total_sums_ + kNumTotals);
  values.insert(values.end(), total_comp_, total_comp_ + kNumTotals);
}

void BatchReduction::add(const BatchTally& t) {
  const double n = static_cast<double>(t.photons);
  fluence_.add(t.fluence.data(), nullptr, n);  // (a no-op when empty)
  if (want_.psi) add_psi(t, n);
  if (want_.moments) add_moments(t, n);
  add_totals(t, n);
  cosine_.add(t.cos_wc.data(), t.cos_w.data(), n);
}

void BatchReduction::add_psi(const BatchTally& t, double n) {
  const size_t b1 = bins_, b2 = 2 * bins_, b3 = 3 * bins_, b4 = 4 * bins_;  // orders 1..4+
  for (size_t b = 0; b < bins_; ++b)
    psi_sum_[b] = t.fluence[b1 + b] + t.fluence[b2 + b] + t.fluence[b3 + b] + t.fluence[b4 + b];
  psi_.add(psi_sum_.data(), nullptr, n);
}

void BatchReduction::add_moments(const BatchTally& t, double n) {
  for (size_t i = 0; i < planes_; ++i) {
    m0_scat_[i] = m2_scat_[i] = 0;
    for (int o = 1; o < kOrders; ++o) {
      m0_scat_[i] += t.m0[o * planes_ + i];
      m2_scat_[i] += t.m2[o * planes_ + i];
    }
  }
  planes_scat_.add(m2_scat_.data(), m0_scat_.data(), n);
  planes_in_.add(t.m2_in.data(), t.m0_in.data(), n);
  m0_order_.add(t.m0.data(), nullptr, n);
  m2_order_.add(t.m2.data(), nullptr, n);
}

void BatchReduction::add_totals(const BatchTally& t, double n) {
  double batch_totals[kNumTotals];
  for (int q = 0; q < kNumTotals; ++q) batch_totals[q] = t.total(q);
  totals_.add(batch_totals, nullptr, n);
  for (int q = 0; q < kNumTotals; ++q) {  // Neumaier, as within the batches
    const double a = total_sums_[q], b = batch_totals[q], c = a + b;
    total_comp_[q] += std::abs(a) >= std::abs(b) ? (a - c) + b : (b - c) + a;
    total_sums_[q] = c;
  }
}

double BatchReduction::median_rel_se_psi() const {
  std::vector<double> rel;
  const int nz = grid_.nz, nr = grid_.nr, inner = (nr + 1) / 2;
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < inner; ++j) {
      const size_t b = static_cast<size_t>(i) * nr + j;
      if (psi_.mean(b) > 0) rel.push_back(psi_.se(b) / psi_.mean(b));
    }
  if (rel.empty()) return kInf;
  const size_t k = rel.size() / 2;
  std::nth_element(rel.begin(), rel.begin() + static_cast<long>(k), rel.end());
  return rel[k];
}

void BatchReduction::fill(PhotonCountResult& res, uint64_t photons) const {
  fill_fluence(res);
  if (want_.moments) fill_moments(res);
  fill_totals(res, photons);
  const size_t n_cos = cosine_.size();
  res.mean_cosine.mean.resize(n_cos);
  res.mean_cosine.se.resize(n_cos);
  for (size_t k = 0; k < n_cos; ++k) {
    res.mean_cosine.mean[k] = cosine_.ratio(k);
    res.mean_cosine.se[k] = cosine_.ratio_se(k);
  }
}

void BatchReduction::fill_fluence(PhotonCountResult& res) const {
  auto per_volume = [&](size_t b) { return 1.0 / grid_.volume(static_cast<int>(b % grid_.nr)); };
  for (int o = 0; o < kOrders; ++o)
    if (o == 0 ? want_.direct : want_.orders) fill_tally(res.order[o], fluence_, o * bins_, bins_, per_volume);
  if (want_.psi) fill_tally(res.psi, psi_, 0, bins_, per_volume);
}

void BatchReduction::fill_moments(PhotonCountResult& res) const {
  for (int o = 0; o < kOrders; ++o) {
    fill_tally(res.M0_order[o], m0_order_, o * planes_, planes_, one);
    fill_tally(res.M2_order[o], m2_order_, o * planes_, planes_, one);
  }
  fill_tally(res.M2, planes_scat_, 0, planes_, one);
  fill_tally(res.M2_in, planes_in_, 0, planes_, one);
  fill_pair(res.M0, res.r2, planes_scat_);
  fill_pair(res.M0_in, res.r2_in, planes_in_);
}

void BatchReduction::fill_totals(PhotonCountResult& res, uint64_t photons) const {
  res.totals_mean.resize(kNumTotals);
  res.totals_se.resize(kNumTotals);
  for (int q = 0; q < kNumTotals; ++q) {
    // Plain sums / N keep the energy balance exact to rounding.
    res.totals_mean[q] = photons ? (total_sums_[q] + total_comp_[q]) / static_cast<double>(photons) : 0.0;
    res.totals_se[q] = totals_.se(q);
  }
}

}  // namespace bs::pc
