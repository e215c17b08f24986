#pragma once
// A reference made of chunks: K runs of one reference method on one scene,
// each its own job (own seed, own cache key), merged when a row is scored.
// Chunk 0 is the reference a sweep without chunks runs (same seed, same key),
// so a one-chunk reference is today's reference and a larger one extends it
// without recomputing anything. Merge of chunks k = 0..K-1 with n_k samples
// each (N = sum n_k), per value channel c with a variance channel c.var:
//   mean(c)  = sum n_k mean_k(c) / N
//   var(c)   = sum (n_k / N)^2 var_k(c)       (variance of the merged mean)
//   variance_dof = sum dof_k                   (exact for equal n_k, which
//                                               make_plan always gives)
// Channels without a .var partner (a path tracer's resume state) and the
// per-run statistics in the metadata are not merged; they are left out.
#include <cstdint>
#include <string>
#include <vector>

#include "core/util/image.h"

namespace bs::cmp {

// Seed of chunk k: the reference's own seed for k = 0, else a 64-bit mix of
// (seed, k). The tools hash seeds into their streams (core/util/rng.h), so any two
// distinct seeds are independent; the mix keeps chunk seeds away from the
// small seeds users give methods.
uint64_t chunk_seed(uint64_t seed, uint64_t k);

struct ChunkInput {
  const Image* out = nullptr;
  uint64_t samples = 0;   // n_k (samples_done, else the budget)
  std::string key;        // cache key, recorded in the merged metadata
};

// Throws std::runtime_error if the chunks differ in size or channels.
// Metadata: chunk 0's, less per-run entries, plus reference_chunks (K),
// reference_chunk_keys (space-separated), samples (N), variance_dof.
Image merge_chunks(const std::vector<ChunkInput>& chunks);

}  // namespace bs::cmp
