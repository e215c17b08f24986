// Tracing of a pass's JoinPool (join_pool.h): chunks of subpaths in
// parallel, each from its own random stream, concatenated in chunk order so
// that the pool is the same for any thread count.
#include "pathtracer/join_pool.h"

#include <memory>

#include "core/util/parallel.h"
#include "pathtracer/integrator.h"

namespace bs::pt {

namespace {
constexpr uint64_t kJoinStream = 5ull << 60;  // apart from pixels, light tracing and the guides' training
constexpr size_t kChunk = 256;
}  // namespace

void Integrator::trace_join_subpath(size_t b, Sampler& s, LightSubpath& sub, int max_j) const {
  sub.n = 0;
  sub.pc_C3 = 0;
  walk_light(ctx_, lines_[b].beam(), max_j, s, [&](int j, const LightVertex& v) {
    sub.store(j, v, guide_);
    return true;
  }, light_guide());
  if (sub.n >= 3) {
    sub.pc_C3 = last_vertex_density(medium_vertex(sub.v[2].y, sub.v[3].din), lines_[b], sub.v[1].y);
    sub.finish_above();
  }
}

void Integrator::trace_join_pool(uint64_t seed, uint64_t pass, size_t per_beam, bool full_length, JoinPool& pool) const {
  const int max_j = full_length ? std::min(ctx_.options.max_depth, kMaxMisVertices)
                                : std::min(kMaxJoinVertices, ctx_.options.max_depth - 1);
  const size_t chunks = (per_beam + kChunk - 1) / kChunk, nb = lines_.size();
  struct Part {
    std::vector<LightVertex> v;
    std::vector<double> above, pc_C3;
    std::vector<uint32_t> n;
  };
  std::vector<Part> parts(chunks * nb);
  parallel_for(parts.size(), [&](size_t c) {
    const auto own = std::make_unique<LightSubpath>();  // large: one per chunk, reused by its subpaths
    LightSubpath& sub = *own;
    const size_t b = c / chunks, q0 = (c % chunks) * kChunk, q1 = std::min(per_beam, q0 + kChunk);
    Part& part = parts[c];
    for (size_t q = q0; q < q1; ++q) {
      Sampler s(seed, kJoinStream + (static_cast<uint64_t>(b) << 40) + q, pass);
      trace_join_subpath(b, s, sub, max_j);
      part.v.insert(part.v.end(), sub.v + 1, sub.v + 1 + sub.n);
      part.above.insert(part.above.end(), sub.above + 1, sub.above + 1 + sub.n);
      part.n.push_back(static_cast<uint32_t>(sub.n));
      part.pc_C3.push_back(sub.pc_C3);
    }
  });
  // Concatenate in chunk order; index 0 is a placeholder, so that get()'s
  // one-based pointers stay inside the arrays.
  size_t total = 1, count = 0;
  for (const Part& part : parts) total += part.v.size(), count += part.n.size();
  pool.per_beam = per_beam;
  pool.v.assign(1, LightVertex{});
  pool.above.assign(1, 0.0);
  pool.v.reserve(total);
  pool.above.reserve(total);
  pool.off.clear();
  pool.n.clear();
  pool.pc_C3.clear();
  pool.off.reserve(count);
  for (const Part& part : parts) {
    size_t at = pool.v.size();
    for (uint32_t k : part.n) {
      pool.off.push_back(static_cast<uint32_t>(at));
      at += k;
    }
    pool.n.insert(pool.n.end(), part.n.begin(), part.n.end());
    pool.pc_C3.insert(pool.pc_C3.end(), part.pc_C3.begin(), part.pc_C3.end());
    pool.v.insert(pool.v.end(), part.v.begin(), part.v.end());
    pool.above.insert(pool.above.end(), part.above.begin(), part.above.end());
  }
  pool.hot.resize(6 * pool.v.size());
  for (size_t k = 0; k < pool.v.size(); ++k) {
    const LightVertex& x = pool.v[k];
    float* h = &pool.hot[6 * k];
    h[0] = float(x.y.x), h[1] = float(x.y.y), h[2] = float(x.y.z);
    h[3] = float(x.din.x), h[4] = float(x.din.y), h[5] = float(x.din.z);
  }
}

}  // namespace bs::pt
