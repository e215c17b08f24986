#pragma once
// Threading: oneTBB under a process-wide thread limit. Work is split into
// fixed chunks whose results are combined in index order, so the output does
// not depend on the thread count or on scheduling.
#include <cstddef>
#include <functional>
#include <memory>

namespace bs {

// Limits TBB to `threads` workers for its lifetime (0 = all cores).
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  static int hardware_threads();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Calls body(i) for every i in [0, n), in parallel, at most `grain` per task.
void parallel_for(size_t n, const std::function<void(size_t)>& body, size_t grain = 1);

}  // namespace bs
