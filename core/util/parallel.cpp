#include "core/util/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <optional>

namespace bs {

struct ThreadLimit::Impl {
  std::optional<tbb::global_control> control;
};

ThreadLimit::ThreadLimit(int threads) : impl_(std::make_unique<Impl>()) {
  if (threads > 0) impl_->control.emplace(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(threads));
}
ThreadLimit::~ThreadLimit() = default;

int ThreadLimit::hardware_threads() { return tbb::info::default_concurrency(); }

void parallel_for(size_t n, const std::function<void(size_t)>& body, size_t grain) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, grain), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) body(i);
  });
}

}  // namespace bs
