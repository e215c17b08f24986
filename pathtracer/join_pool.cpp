// Tracing of a pass's JoinPool (join_pool.h): chunks of subpaths in
// parallel, each from its own random stream, concatenated in chunk order so
// that the pool is the same for any thread count.
#include "pathtracer/join_pool.h"

#include <algorithm>
#include <cmath>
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
  build_group_spheres(pool);
}

void build_group_spheres(JoinPool& pool) {
  // Each subpath's groups of kJoinGroup vertices: the centre of their
  // bounding box and the largest distance from it to one of their float
  // positions, raised by a relative 1e-5 (and 1e-5 of the coordinates'
  // size): join_thinning.h's group_bound needs that margin inside the sphere.
  pool.boff.resize(pool.n.size());
  pool.bound.clear();
  for (size_t q = 0; q < pool.n.size(); ++q) {
    pool.boff[q] = static_cast<uint32_t>(pool.bound.size() / 4);
    for (uint32_t g0 = 0; g0 < pool.n[q]; g0 += kJoinGroup) {
      const float* h = &pool.hot[6 * (pool.off[q] + g0)];
      const int m = static_cast<int>(std::min<uint32_t>(kJoinGroup, pool.n[q] - g0));
      float lo[3] = {h[0], h[1], h[2]}, hi[3] = {h[0], h[1], h[2]};
      for (int j = 1; j < m; ++j)
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], h[6 * j + a]), hi[a] = std::max(hi[a], h[6 * j + a]);
      const float c[3] = {0.5f * (lo[0] + hi[0]), 0.5f * (lo[1] + hi[1]), 0.5f * (lo[2] + hi[2])};
      float r2 = 0;
      for (int j = 0; j < m; ++j) {
        const float dx = h[6 * j] - c[0], dy = h[6 * j + 1] - c[1], dz = h[6 * j + 2] - c[2];
        r2 = std::max(r2, dx * dx + dy * dy + dz * dz);
      }
      const float scale = std::abs(c[0]) + std::abs(c[1]) + std::abs(c[2]);
      pool.bound.insert(pool.bound.end(), {c[0], c[1], c[2], std::sqrt(r2) * (1 + 1e-5f) + 1e-5f * (scale + 1e-3f)});
    }
  }
}

}  // namespace bs::pt
