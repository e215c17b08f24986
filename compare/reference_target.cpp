#include "reference_target.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "metrics.h"

namespace bs::cmp {

// Reference budget reaching the target noise, from the pilot's noise floor;
// 0 while the pilot is not in the cache.
uint64_t CacheProbe::target_budget(const ReferenceSpec& r, const Job& pilot, const MetricsSpec& m) const {
  const auto res = cache_.load(pilot);
  if (!res) return 0;
  const std::string ch = value_channel(pilot.kind);
  const Image& im = res->out;
  if (im.channel_index(ch + ".var") < 0) return r.budget;
  const double nf0 = reference_noise_floor(pilot.kind, im.width, im.height, im.channel(ch), &im.channel(ch + ".var"), m,
                                           psi_dr_of(im));
  // Noise falls as 1/sqrt(budget): the budget that reaches the target, 10%
  // over for the pilot's own noise, in whole multiples of the pilot's.
  if (!std::isfinite(nf0)) return r.max_budget;
  const double want = 1.1 * static_cast<double>(r.budget) * (nf0 * nf0) / (r.target_noise * r.target_noise);
  if (want <= static_cast<double>(r.budget)) return r.budget;
  if (want >= static_cast<double>(r.max_budget)) return r.max_budget;
  const uint64_t k = static_cast<uint64_t>(std::ceil(want / static_cast<double>(r.budget)));
  return std::min(k * r.budget, r.max_budget);
}

// Chunks a target-noise reference needs, from the chunks 0..n-1 already in
// the cache (merged as reference_chunks.h merges them, value channel only):
// n when their floor meets the target or n is the cap, else the prediction
// ceil(1.1 n nf^2 / target^2), at least n + 1. 0 while chunk 0 is missing.
// present: n.
uint64_t CacheProbe::target_chunks(uint64_t& present, const ReferenceSpec& r, const std::function<Job(uint64_t)>& chunk,
                                   const MetricsSpec& m) const {
  std::vector<double> s1, s2;  // sum n_k mean_k, sum n_k^2 var_k
  double n_total = 0;
  int w = 0, h = 0;
  double dr = 0;
  uint64_t n = 0;
  bool has_var = true;
  for (; n < r.max_chunks; ++n) {
    const Job j = chunk(n);
    const auto res = cache_.load(j);
    if (!res) break;
    const std::string ch = value_channel(j.kind);
    const Image& im = res->out;
    const double nk = static_cast<double>(res->samples_done ? res->samples_done : j.budget);
    const auto& mean = im.channel(ch);
    if (n == 0) w = im.width, h = im.height, dr = psi_dr_of(im), s1.assign(mean.size(), 0.0), s2.assign(mean.size(), 0.0);
    if (mean.size() != s1.size()) break;  // a chunk of another raster: recomputed as missing would be
    has_var = has_var && im.channel_index(ch + ".var") >= 0;
    for (size_t p = 0; p < mean.size(); ++p) {
      s1[p] += nk * static_cast<double>(mean[p]);
      if (has_var) s2[p] += nk * nk * static_cast<double>(im.channel(ch + ".var")[p]);
    }
    n_total += nk;
  }
  present = n;
  if (n == 0) return 0;
  std::vector<float> mean(s1.size()), var(s1.size());
  for (size_t p = 0; p < s1.size(); ++p) {
    mean[p] = static_cast<float>(s1[p] / n_total);
    var[p] = static_cast<float>(s2[p] / (n_total * n_total));
  }
  const double nf = reference_noise_floor(chunk(0).kind, w, h, mean, has_var ? &var : nullptr, m, dr);
  if (nf <= r.target_noise || n >= r.max_chunks) return n;
  const double want = std::isfinite(nf) ? std::ceil(1.1 * static_cast<double>(n) * nf * nf / (r.target_noise * r.target_noise))
                                        : static_cast<double>(r.max_chunks);
  return std::min<uint64_t>(r.max_chunks, std::max<uint64_t>(n + 1, static_cast<uint64_t>(std::min(want, 1e15))));
}

}  // namespace bs::cmp
