#pragma once
// Target-noise references, the executor's side: how far a reference's runs
// in the cache are from its target noise floor, answered to the planner
// (plan.h ReferenceProbe), which never opens the cache itself.
//   One run: a pilot at `budget` measures the floor nf0; the reference runs
//     at k * budget, k = ceil(1.1 nf0^2 / target^2) (noise falls as
//     1/sqrt(budget); 10% over for the pilot's own noise), at most max_budget.
//   Chunks: the chunks 0..n-1 in the cache, merged as reference_chunks.h
//     merges them (value channel only), give the floor nf: n chunks when it
//     meets the target or n is the cap, else ceil(1.1 n nf^2 / target^2), at
//     least n + 1.
#include "cache.h"
#include "plan.h"

namespace bs::cmp {

class CacheProbe : public ReferenceProbe {
 public:
  explicit CacheProbe(const Cache& cache) : cache_(cache) {}
  uint64_t target_budget(const ReferenceSpec& r, const Job& pilot, const MetricsSpec& m) const override;
  uint64_t target_chunks(uint64_t& present, const ReferenceSpec& r, const std::function<Job(uint64_t)>& chunk,
                         const MetricsSpec& m) const override;

 private:
  const Cache& cache_;
};

}  // namespace bs::cmp
