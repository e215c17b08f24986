#include "batch_tally.h"

#include <algorithm>
#include <cmath>

#include "core/util/parallel.h"

namespace bs::pc {

BatchTally::BatchTally(int nz_, int nr_, size_t n_cos)
    : nz(nz_), nr(nr_),
      fluence(static_cast<size_t>(kOrders) * nz_ * nr_),
      m0(static_cast<size_t>(kOrders) * (nz_ + 1)),
      m2(static_cast<size_t>(kOrders) * (nz_ + 1)),
      m0_in(static_cast<size_t>(nz_) + 1),
      m2_in(static_cast<size_t>(nz_) + 1),
      cos_w(n_cos), cos_wc(n_cos), scratch(nz_, nr_) {}

void BatchTally::clear() {
  photons = 0;
  std::fill(fluence.begin(), fluence.end(), 0.0);
  std::fill(m0.begin(), m0.end(), 0.0);
  std::fill(m2.begin(), m2.end(), 0.0);
  std::fill(m0_in.begin(), m0_in.end(), 0.0);
  std::fill(m2_in.begin(), m2_in.end(), 0.0);
  std::fill(std::begin(totals), std::end(totals), 0.0);
  std::fill(std::begin(totals_c), std::end(totals_c), 0.0);
  std::fill(cos_w.begin(), cos_w.end(), 0.0);
  std::fill(cos_wc.begin(), cos_wc.end(), 0.0);
}

void BatchTally::add_totals(const double* v) {
  for (int q = 0; q < kNumTotals; ++q) {
    const double s = totals[q], t = s + v[q];
    totals_c[q] += std::abs(s) >= std::abs(v[q]) ? (s - t) + v[q] : (v[q] - t) + s;
    totals[q] = t;
  }
}

BatchMoments::BatchMoments(size_t n, bool paired)
    : paired_(paired), mean_x_(n), s_x_(n), mean_y_(paired ? n : 0), s_y_(paired ? n : 0), c_xy_(paired ? n : 0) {}

void BatchMoments::add(const double* x, const double* y, double n_b) {
  if (!(n_b > 0)) return;
  ++batches_;
  const double w_new = w_ + n_b, f = n_b / w_new, inv = 1.0 / n_b;
  // Each element is independent, so chunks may run in parallel; within an
  // element the batches still arrive in order, so the result is deterministic.
  const size_t n = mean_x_.size(), chunk = 4096;
  auto body = [&](size_t c) {
    const size_t end = std::min(n, (c + 1) * chunk);
    for (size_t i = c * chunk; i < end; ++i) {
      const double mx = x[i] * inv, dx = mx - mean_x_[i];
      mean_x_[i] += dx * f;
      s_x_[i] += n_b * dx * (mx - mean_x_[i]);
      if (paired_) {
        const double my = y[i] * inv, dy = my - mean_y_[i];
        mean_y_[i] += dy * f;
        s_y_[i] += n_b * dy * (my - mean_y_[i]);
        c_xy_[i] += n_b * dx * (my - mean_y_[i]);
      }
    }
  };
  const size_t chunks = (n + chunk - 1) / chunk;
  if (chunks > 1) parallel_for(chunks, body);
  else if (chunks == 1) body(0);
  w_ = w_new;
}

void BatchMoments::save(std::vector<double>& out) const {
  out.push_back(static_cast<double>(batches_));  // exact below 2^53
  out.push_back(w_);
  for (const auto* v : {&mean_x_, &s_x_, &mean_y_, &s_y_, &c_xy_}) out.insert(out.end(), v->begin(), v->end());
}

size_t BatchMoments::load(const double* in, size_t available) {
  if (available < state_size()) return 0;
  batches_ = static_cast<uint64_t>(in[0]);
  w_ = in[1];
  size_t k = 2;
  for (auto* v : {&mean_x_, &s_x_, &mean_y_, &s_y_, &c_xy_}) {
    std::copy(in + k, in + k + v->size(), v->begin());
    k += v->size();
  }
  return k;
}

namespace {
double var_of_mean(double s, uint64_t batches, double w) {
  return batches > 1 ? std::max(0.0, s) / (static_cast<double>(batches - 1) * w) : 0.0;
}
}  // namespace

double BatchMoments::se(size_t i) const { return std::sqrt(var_of_mean(s_x_[i], batches_, w_)); }
double BatchMoments::se_y(size_t i) const { return std::sqrt(var_of_mean(s_y_[i], batches_, w_)); }

double BatchMoments::ratio(size_t i) const { return mean_y_[i] != 0 ? mean_x_[i] / mean_y_[i] : 0.0; }

double BatchMoments::ratio_se(size_t i) const {
  if (mean_y_[i] == 0 || batches_ < 2) return 0.0;
  const double r = ratio(i), k = 1.0 / (static_cast<double>(batches_ - 1) * w_);
  const double v = (s_x_[i] - 2 * r * c_xy_[i] + r * r * s_y_[i]) * k / (mean_y_[i] * mean_y_[i]);
  return std::sqrt(std::max(0.0, v));
}

}  // namespace bs::pc
